/*
 * stages.c: the step's stages through the C ABI.
 *
 *     stages ASSET.dwa
 *
 * Steps state A with dw_step and state B (a shared one) with the stages — dw_project,
 * dw_integrate, dw_reconstruct over the stored nodes in three ranges, dw_reconstruct_correct
 * over the output nodes in two halves — under gravity, with node forces every third step,
 * and checks every step: B's displacements are A's, bit for bit, and one dw_reconstruct_correct
 * over all the output nodes gives the two halves'. Then the refusals: a reversed, an
 * out-of-bounds and a mismatched range (DW_E_NODE_RANGE) and a modal force not r long
 * (DW_E_FORCE_MODES) write nothing. Prints one line per check and exits 0 only if every one
 * holds.
 */
#include "deepwarp.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define STEPS 40

static int failures = 0;

static void expect(const char *what, int32_t got, int32_t want) {
    int ok = got == want;
    printf("%s %s: got %d (%s), want %d\n", ok ? "ok" : "FAIL", what, (int)got,
           dw_error_string(got), (int)want);
    if (!ok) failures++;
}

static void check(const char *what, int holds) {
    printf("%s %s\n", holds ? "ok" : "FAIL", what);
    if (!holds) failures++;
}

static size_t round16(size_t n) { return (n + 15) / 16 * 16; }

static void *alloc16(size_t n) { return aligned_alloc(16, round16(n == 0 ? 1 : n)); }

static uint8_t *read_asset(const char *path, size_t *len) {
    FILE *f = fopen(path, "rb");
    if (!f) return NULL;
    fseek(f, 0, SEEK_END);
    long n = ftell(f);
    fseek(f, 0, SEEK_SET);
    uint8_t *bytes = alloc16((size_t)n);
    if (n <= 0 || fread(bytes, 1, (size_t)n, f) != (size_t)n) {
        fclose(f);
        return NULL;
    }
    fclose(f);
    *len = (size_t)n;
    return bytes;
}

int main(int argc, char **argv) {
    if (argc < 2) {
        fprintf(stderr, "usage: stages ASSET.dwa\n");
        return 2;
    }
    size_t len = 0;
    uint8_t *asset = read_asset(argv[1], &len);
    if (!asset) {
        fprintf(stderr, "stages: cannot read %s\n", argv[1]);
        return 2;
    }
    DwModel *model = alloc16(dw_model_size());
    expect("init", dw_model_init(model, asset, len), DW_OK);
    size_t r = dw_mode_count(model), n = dw_output_count(model), stored = dw_stored_count(model);
    check("the model has modes, output and stored nodes", r > 0 && n > 1 && stored > 2);
    check("the asset keeps the stored nodes' linear displacements",
          dw_keeps_linear_displacements(model) == 1);
    check("a NULL model keeps none and has no nodes",
          dw_keeps_linear_displacements(NULL) == 0 && dw_stored_count(NULL) == 0);

    size_t prepared_size = dw_prepared_size(model), shared_size = dw_shared_state_size(model);
    size_t inline_size = dw_state_size(model);
    DwPrepared *prepared = alloc16(prepared_size);
    expect("prepared", dw_prepared_init(model, prepared, prepared_size), DW_OK);
    DwState *a = alloc16(inline_size), *b = alloc16(shared_size);
    expect("state A", dw_state_init(model, a, inline_size), DW_OK);
    expect("state B", dw_shared_state_init(model, prepared, b, shared_size), DW_OK);

    float *u = malloc(3 * n * sizeof(float)), *w = malloc(3 * n * sizeof(float));
    float *whole = malloc(3 * n * sizeof(float)), *force = malloc(r * sizeof(float));
    float *forces = malloc(3 * stored * sizeof(float));
    for (size_t k = 0; k < 3 * stored; k++) forces[k] = (k % 3 == 2) ? -0.002f : 0.0005f;
    size_t half = n / 2, third = stored / 3;
    int same = 1, same_whole = 1, all_ok = 1;
    for (int step = 0; step < STEPS; step++) {
        const float g[3] = {0.0f, -9.81f, 0.1f * (float)step};
        const float *f = step % 3 == 0 ? forces : NULL;
        size_t f_len = f ? 3 * stored : 0;
        all_ok &= dw_step(model, a, 0.01f, g, f, f_len, u, 3 * n) == DW_OK;
        all_ok &= dw_project(model, b, g, f, f_len, force, r) == DW_OK;
        all_ok &= dw_integrate(model, b, 0.01f, force, r) == DW_OK;
        all_ok &= dw_reconstruct(model, b, 0, third) == DW_OK;
        all_ok &= dw_reconstruct(model, b, third, 2 * third) == DW_OK;
        all_ok &= dw_reconstruct(model, b, 2 * third, stored) == DW_OK;
        all_ok &= dw_reconstruct_correct(model, b, 0, half, w, 3 * half) == DW_OK;
        all_ok &= dw_reconstruct_correct(model, b, half, n, w + 3 * half, 3 * (n - half)) == DW_OK;
        all_ok &= dw_reconstruct_correct(model, b, 0, n, whole, 3 * n) == DW_OK;
        same &= memcmp(u, w, 3 * n * sizeof(float)) == 0;
        same_whole &= memcmp(whole, w, 3 * n * sizeof(float)) == 0;
    }
    check("every stage call succeeded", all_ok);
    check("the stages in order give dw_step's displacements, bit for bit", same);
    check("two halves of the output range give one call's", same_whole);
    int moved = 0;
    for (size_t k = 0; k < 3 * n; k++) moved |= u[k] != 0.0f;
    check("the body moved", moved);

    /* Refusals write nothing. */
    for (size_t k = 0; k < 3 * n; k++) w[k] = 42.0f;
    for (size_t k = 0; k < r; k++) force[k] = 42.0f;
    unsigned char *before = malloc(shared_size);
    memcpy(before, b, shared_size);
    const float g[3] = {0.0f, -9.81f, 0.0f};
    expect("reconstruct_correct: reversed range",
           dw_reconstruct_correct(model, b, half + 1, half, w, 3), DW_E_NODE_RANGE);
    expect("reconstruct_correct: past the output nodes",
           dw_reconstruct_correct(model, b, half, n + 1, w, 3 * (n + 1 - half)), DW_E_NODE_RANGE);
    expect("reconstruct_correct: buffer not 3 per node",
           dw_reconstruct_correct(model, b, 0, half, w, 3 * half - 1), DW_E_NODE_RANGE);
    expect("reconstruct_correct: NULL out", dw_reconstruct_correct(model, b, 0, 1, NULL, 3),
           DW_E_NULL);
    expect("reconstruct_correct: out inside the state",
           dw_reconstruct_correct(model, b, 0, 1, (float *)((char *)b + 64), 3), DW_E_OVERLAP);
    expect("reconstruct: reversed range", dw_reconstruct(model, b, third + 1, third),
           DW_E_NODE_RANGE);
    expect("reconstruct: past the stored nodes", dw_reconstruct(model, b, 0, stored + 1),
           DW_E_NODE_RANGE);
    expect("project: force not r long", dw_project(model, b, g, NULL, 0, force, r - 1),
           DW_E_FORCE_MODES);
    expect("integrate: force not r long", dw_integrate(model, b, 0.01f, force, r + 1),
           DW_E_FORCE_MODES);
    int untouched = 1;
    for (size_t k = 0; k < 3 * n; k++) untouched &= w[k] == 42.0f;
    for (size_t k = 0; k < r; k++) untouched &= force[k] == 42.0f;
    check("refused stage calls wrote no output", untouched);
    check("refused stage calls left the state as it was", memcmp(before, b, shared_size) == 0);

    printf("%d failures\n", failures);
    free(before);
    free(forces);
    free(force);
    free(whole);
    free(w);
    free(u);
    free(b);
    free(a);
    free(prepared);
    free(model);
    free(asset);
    return failures == 0 ? 0 : 1;
}
