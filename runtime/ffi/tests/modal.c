/*
 * modal.c: the modal state through the C ABI.
 *
 *     modal ASSET.dwa
 *
 * Steps one instance of ASSET (built with a period correction) under gravity and checks, in
 * C: the modal state, masses and energy at rest; after the steps, the masses the period
 * correction raised and the energy; that a memcpy of the state's bytes steps exactly as the
 * original (save and restore); that a pose set with dw_set_modal_state reads back as set; that
 * dw_reset steps as a fresh state; and that a refused call writes nothing. Prints one line per
 * check and exits 0 only if every one holds.
 */
#include "deepwarp.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static int failures = 0;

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

static int all_equal(const float *x, size_t n, float value) {
    for (size_t k = 0; k < n; k++)
        if (x[k] != value) return 0;
    return 1;
}

int main(int argc, char **argv) {
    if (argc < 2) {
        fprintf(stderr, "usage: modal ASSET.dwa\n");
        return 2;
    }
    size_t len = 0;
    uint8_t *asset = read_asset(argv[1], &len);
    if (!asset) {
        fprintf(stderr, "modal: cannot read %s\n", argv[1]);
        return 2;
    }
    DwModel *model = alloc16(dw_model_size());
    if (dw_model_init(model, asset, len) != DW_OK) {
        fprintf(stderr, "modal: %s is not a valid asset\n", argv[1]);
        return 2;
    }
    size_t r = dw_mode_count(model), size = dw_state_size(model), n = dw_output_count(model);
    check("the model has modes", r > 0);
    DwState *a = alloc16(size), *copy = alloc16(size), *fresh = alloc16(size);
    float *q = malloc(r * sizeof(float)), *v = malloc(r * sizeof(float));
    float *acc = malloc(r * sizeof(float)), *mu = malloc(r * sizeof(float));
    float *u = malloc(3 * n * sizeof(float)), *w = malloc(3 * n * sizeof(float));
    float energy = -1.0f;
    check("state init", dw_state_init(model, a, size) == DW_OK);

    check("read at rest", dw_modal_state(model, a, q, v, acc, r) == DW_OK);
    check("at rest q, velocities, accelerations are 0",
          all_equal(q, r, 0.0f) && all_equal(v, r, 0.0f) && all_equal(acc, r, 0.0f));
    check("masses at rest", dw_modal_masses(model, a, mu, r) == DW_OK && all_equal(mu, r, 1.0f));
    check("energy at rest", dw_modal_energy(model, a, &energy) == DW_OK && energy == 0.0f);

    const float g[3] = {0.0f, -9.81f, 0.0f};
    int stepped = 1;
    for (int k = 0; k < 40; k++) stepped &= dw_step(model, a, 0.01f, g, NULL, 0, u, 3 * n) == DW_OK;
    check("40 steps under gravity", stepped);
    check("read after the steps", dw_modal_state(model, a, q, v, acc, r) == DW_OK);
    check("the body moved", !all_equal(q, r, 0.0f) && !all_equal(v, r, 0.0f));
    int heavier = 0, below = 0;
    check("masses after the steps", dw_modal_masses(model, a, mu, r) == DW_OK);
    for (size_t j = 0; j < r; j++) {
        heavier |= mu[j] > 1.0f;
        below |= mu[j] < 1.0f;
    }
    check("the period correction raised a mass, and lowered none", heavier && !below);
    check("energy after the steps", dw_modal_energy(model, a, &energy) == DW_OK && energy > 0.0f);

    /* Save and restore by copying the bytes: both step alike. */
    memcpy(copy, a, size);
    int same = 1;
    for (int k = 0; k < 20; k++) {
        same &= dw_step(model, a, 0.01f, g, NULL, 0, u, 3 * n) == DW_OK;
        same &= dw_step(model, copy, 0.01f, g, NULL, 0, w, 3 * n) == DW_OK;
        same &= memcmp(u, w, 3 * n * sizeof(float)) == 0;
    }
    check("a copied state steps exactly as the original", same);

    /* A pose set reads back as set. */
    for (size_t j = 0; j < r; j++) {
        q[j] = j == 0 ? 0.5f : 0.0f;
        v[j] = j == 1 ? -0.25f : 0.0f;
        acc[j] = 0.0f;
    }
    check("set a pose", dw_set_modal_state(model, a, q, v, acc, r) == DW_OK);
    float *q2 = malloc(r * sizeof(float)), *v2 = malloc(r * sizeof(float));
    check("read the pose back", dw_modal_state(model, a, q2, v2, NULL, r) == DW_OK);
    check("the pose is as set", memcmp(q, q2, r * sizeof(float)) == 0 &&
                                    memcmp(v, v2, r * sizeof(float)) == 0);
    check("masses after a set are 1", dw_modal_masses(model, a, mu, r) == DW_OK && all_equal(mu, r, 1.0f));

    /* Reset: steps as a fresh state. */
    check("reset", dw_reset(model, a) == DW_OK);
    check("fresh state", dw_state_init(model, fresh, size) == DW_OK);
    same = 1;
    for (int k = 0; k < 10; k++) {
        same &= dw_step(model, a, 0.01f, g, NULL, 0, u, 3 * n) == DW_OK;
        same &= dw_step(model, fresh, 0.01f, g, NULL, 0, w, 3 * n) == DW_OK;
        same &= memcmp(u, w, 3 * n * sizeof(float)) == 0;
    }
    check("a reset state steps as a fresh one", same);

    /* Refused: a wrong length writes nothing. */
    for (size_t j = 0; j < r; j++) q2[j] = 7.0f;
    check("a wrong length is refused", dw_modal_state(model, a, q2, NULL, NULL, r + 1) == DW_E_STATE_LENGTH);
    check("the refused call wrote nothing", all_equal(q2, r, 7.0f));

    printf("%d failures\n", failures);
    free(v2);
    free(q2);
    free(w);
    free(u);
    free(mu);
    free(acc);
    free(v);
    free(q);
    free(fresh);
    free(copy);
    free(a);
    free(model);
    free(asset);
    return failures == 0 ? 0 : 1;
}
