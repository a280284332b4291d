/*
 * shared.c: states made against one shared DwPrepared, through the C ABI.
 *
 *     shared ASSET_A.dwa ASSET_B.dwa
 *
 * Prints the bytes per instance of A (`bytes inline <n> shared <n> prepared <n>`), then
 * checks: 8 shared states over one prepared step exactly (every byte of every output, and
 * their modal states) as 8 inline states under the same 8 loads; the prepared is never
 * written by a step; a memcpy of a shared state steps as the original; and the misuses are
 * refused with nothing written: NULL pointers, misaligned memory, short buffers, a prepared
 * of B or one never written (DW_E_WRONG_PREPARED), a state inside its prepared or over the
 * asset, a prepared over the asset (DW_E_OVERLAP), and a shared state whose prepared was
 * written again for B. Prints one line per check and exits 0 only if every one holds.
 */
#include "deepwarp.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define INSTANCES 8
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

static int all_bytes(const unsigned char *p, size_t n, unsigned char value) {
    for (size_t k = 0; k < n; k++)
        if (p[k] != value) return 0;
    return 1;
}

int main(int argc, char **argv) {
    if (argc < 3) {
        fprintf(stderr, "usage: shared ASSET_A.dwa ASSET_B.dwa\n");
        return 2;
    }
    size_t len_a = 0, len_b = 0;
    uint8_t *asset_a = read_asset(argv[1], &len_a), *asset_b = read_asset(argv[2], &len_b);
    if (!asset_a || !asset_b) {
        fprintf(stderr, "shared: cannot read the assets\n");
        return 2;
    }
    DwModel *model = alloc16(dw_model_size()), *other = alloc16(dw_model_size());
    expect("init A", dw_model_init(model, asset_a, len_a), DW_OK);
    expect("init B", dw_model_init(other, asset_b, len_b), DW_OK);

    size_t inline_size = dw_state_size(model), shared_size = dw_shared_state_size(model);
    size_t prepared_size = dw_prepared_size(model);
    printf("bytes inline %zu shared %zu prepared %zu\n", inline_size, shared_size,
           prepared_size);
    check("a shared state is smaller than an inline one", shared_size < inline_size);
    check("sizes of a NULL model are 0",
          dw_shared_state_size(NULL) == 0 && dw_prepared_size(NULL) == 0);

    /* The prepared: refusals first, on memory that must stay untouched. */
    unsigned char *raw = alloc16(prepared_size + 32);
    memset(raw, 0xCD, prepared_size + 32);
    expect("prepared init: NULL prepared", dw_prepared_init(model, NULL, prepared_size),
           DW_E_NULL);
    expect("prepared init: NULL model", dw_prepared_init(NULL, (DwPrepared *)raw, prepared_size),
           DW_E_NULL);
    expect("prepared init: misaligned",
           dw_prepared_init(model, (DwPrepared *)(raw + 4), prepared_size),
           DW_E_STORAGE_MISALIGNED);
    expect("prepared init: short buffer",
           dw_prepared_init(model, (DwPrepared *)raw, prepared_size - 1),
           DW_E_STORAGE_TOO_SMALL);
    expect("prepared init: over the asset",
           dw_prepared_init(model, (DwPrepared *)asset_a, len_a), DW_E_OVERLAP);
    check("refused prepared inits wrote nothing", all_bytes(raw, prepared_size + 32, 0xCD));

    DwPrepared *prepared = alloc16(prepared_size);
    expect("prepared init", dw_prepared_init(model, prepared, prepared_size), DW_OK);
    size_t other_prepared_size = dw_prepared_size(other);
    DwPrepared *foreign = alloc16(other_prepared_size);
    expect("prepared init B", dw_prepared_init(other, foreign, other_prepared_size), DW_OK);
    unsigned char *zeroed = alloc16(prepared_size);
    memset(zeroed, 0, prepared_size);

    /* Shared-state refusals. */
    unsigned char *state_raw = alloc16(shared_size + 32);
    memset(state_raw, 0xCD, shared_size + 32);
    DwState *sr = (DwState *)state_raw;
    unsigned char *big = alloc16(prepared_size + shared_size + 16);
    expect("prepared init in a larger buffer",
           dw_prepared_init(model, (DwPrepared *)big, prepared_size), DW_OK);
    expect("shared init: NULL state", dw_shared_state_init(model, prepared, NULL, shared_size),
           DW_E_NULL);
    expect("shared init: NULL prepared", dw_shared_state_init(model, NULL, sr, shared_size),
           DW_E_NULL);
    expect("shared init: NULL model", dw_shared_state_init(NULL, prepared, sr, shared_size),
           DW_E_NULL);
    expect("shared init: misaligned state",
           dw_shared_state_init(model, prepared, (DwState *)(state_raw + 8), shared_size),
           DW_E_STORAGE_MISALIGNED);
    expect("shared init: misaligned prepared",
           dw_shared_state_init(model, (const DwPrepared *)((const char *)prepared + 4), sr,
                                shared_size),
           DW_E_STORAGE_MISALIGNED);
    expect("shared init: short state", dw_shared_state_init(model, prepared, sr, shared_size - 4),
           DW_E_STORAGE_TOO_SMALL);
    expect("shared init: a prepared of another model",
           dw_shared_state_init(model, foreign, sr, shared_size), DW_E_WRONG_PREPARED);
    expect("shared init: a prepared never written",
           dw_shared_state_init(model, (const DwPrepared *)zeroed, sr, shared_size),
           DW_E_WRONG_PREPARED);
    expect("shared init: the state inside its prepared",
           dw_shared_state_init(model, (const DwPrepared *)big, (DwState *)(big + 16),
                                shared_size),
           DW_E_OVERLAP);
    expect("shared init: the state over the asset",
           dw_shared_state_init(model, prepared, (DwState *)asset_a, shared_size), DW_E_OVERLAP);
    check("refused shared inits wrote nothing", all_bytes(state_raw, shared_size + 32, 0xCD));

    /* 8 shared states over one prepared against 8 inline states. */
    DwState *inline_states[INSTANCES], *shared_states[INSTANCES];
    for (int k = 0; k < INSTANCES; k++) {
        inline_states[k] = alloc16(inline_size);
        shared_states[k] = alloc16(shared_size);
        expect("inline init", dw_state_init(model, inline_states[k], inline_size), DW_OK);
        expect("shared init", dw_shared_state_init(model, prepared, shared_states[k], shared_size),
               DW_OK);
    }
    unsigned char *prepared_before = malloc(prepared_size);
    memcpy(prepared_before, prepared, prepared_size);
    size_t n = dw_output_count(model), r = dw_mode_count(model);
    float *u = malloc(3 * n * sizeof(float)), *w = malloc(3 * n * sizeof(float));
    float *qa = malloc(3 * r * sizeof(float)), *qb = malloc(3 * r * sizeof(float));
    int same_output = 1, same_modal = 1, moved = 0;
    for (int step = 0; step < STEPS; step++)
        for (int k = 0; k < INSTANCES; k++) {
            const float g[3] = {0.5f * (float)k, -9.81f, 1.5f - 0.4f * (float)k};
            int32_t a = dw_step(model, inline_states[k], 0.01f, g, NULL, 0, u, 3 * n);
            int32_t b = dw_step(model, shared_states[k], 0.01f, g, NULL, 0, w, 3 * n);
            if (a != DW_OK || b != DW_OK) {
                expect("step inline", a, DW_OK);
                expect("step shared", b, DW_OK);
            }
            same_output &= memcmp(u, w, 3 * n * sizeof(float)) == 0;
            dw_modal_state(model, inline_states[k], qa, qa + r, qa + 2 * r, r);
            dw_modal_state(model, shared_states[k], qb, qb + r, qb + 2 * r, r);
            same_modal &= memcmp(qa, qb, 3 * r * sizeof(float)) == 0;
            for (size_t j = 0; j < 3 * n; j++) moved |= u[j] != 0.0f;
        }
    check("8 shared states give the outputs of 8 inline states, bit for bit", same_output);
    check("and the same modal states", same_modal);
    check("the states moved", moved);
    check("steps never write the prepared", memcmp(prepared_before, prepared, prepared_size) == 0);

    /* Save and restore: a memcpy of a shared state steps as the original. */
    DwState *copy = alloc16(shared_size);
    memcpy(copy, shared_states[3], shared_size);
    const float g[3] = {0.0f, -9.81f, 0.0f};
    int same_copy = 1;
    for (int step = 0; step < 10; step++) {
        if (dw_step(model, shared_states[3], 0.01f, g, NULL, 0, u, 3 * n) != DW_OK ||
            dw_step(model, copy, 0.01f, g, NULL, 0, w, 3 * n) != DW_OK)
            same_copy = 0;
        same_copy &= memcmp(u, w, 3 * n * sizeof(float)) == 0;
    }
    check("a memcpy of a shared state steps as the original", same_copy);

    /* Calls on a shared state refuse a state of another model and outputs in the prepared. */
    expect("step: model B on a state of A",
           dw_step(other, shared_states[0], 0.01f, g, NULL, 0, u, 3 * dw_output_count(other)),
           DW_E_WRONG_MODEL);
    expect("modal state into the prepared",
           dw_modal_state(model, shared_states[0], (float *)((char *)prepared + 16), NULL, NULL,
                          r),
           DW_E_OVERLAP);

    /* The prepared written again for B: its states are refused, and left as they were. */
    unsigned char *state_before = malloc(shared_size);
    memcpy(state_before, shared_states[0], shared_size);
    memcpy(w, u, 3 * n * sizeof(float));
    expect("prepared init B over A's prepared",
           dw_prepared_init(other, prepared, prepared_size), DW_OK);
    expect("step on a state whose prepared is now B's",
           dw_step(model, shared_states[0], 0.01f, g, NULL, 0, u, 3 * n), DW_E_WRONG_PREPARED);
    check("the refused step changed nothing",
          memcmp(state_before, shared_states[0], shared_size) == 0 &&
              memcmp(u, w, 3 * n * sizeof(float)) == 0);

    printf("%d failures\n", failures);
    for (int k = 0; k < INSTANCES; k++) {
        free(inline_states[k]);
        free(shared_states[k]);
    }
    free(state_before);
    free(copy);
    free(qb);
    free(qa);
    free(w);
    free(u);
    free(prepared_before);
    free(big);
    free(state_raw);
    free(zeroed);
    free(foreign);
    free(prepared);
    free(raw);
    free(other);
    free(model);
    free(asset_b);
    free(asset_a);
    return failures == 0 ? 0 : 1;
}
