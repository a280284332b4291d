/*
 * bad_input.c: every refusal of the C ABI, called from C.
 *
 *     bad_input ASSET_A.dwa ASSET_B.dwa
 *
 * Two different assets (B supplies "a state of another model"). Each case checks the code
 * returned and that a refused call changed nothing: neither the state's bytes nor the output.
 * Prints one line per case and exits 0 only if every case holds.
 */
#include "deepwarp.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static int failures = 0;

static void expect(const char *what, int32_t got, int32_t want) {
    int ok = got == want;
    printf("%s %s: got %d (%s), want %d\n", ok ? "ok" : "FAIL", what, (int)got,
           dw_error_string(got), (int)want);
    if (!ok) failures++;
}

static void expect_true(const char *what, int holds) {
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
    uint8_t *bytes = alloc16((size_t)n + 16);
    if (n <= 0 || fread(bytes, 1, (size_t)n, f) != (size_t)n) {
        fclose(f);
        return NULL;
    }
    fclose(f);
    *len = (size_t)n;
    return bytes;
}

int main(int argc, char **argv) {
    if (argc < 3) {
        fprintf(stderr, "usage: bad_input ASSET_A.dwa ASSET_B.dwa\n");
        return 2;
    }
    size_t len_a = 0, len_b = 0;
    uint8_t *asset_a = read_asset(argv[1], &len_a), *asset_b = read_asset(argv[2], &len_b);
    if (!asset_a || !asset_b) {
        fprintf(stderr, "bad_input: cannot read the assets\n");
        return 2;
    }
    size_t model_size = dw_model_size();
    expect_true("dw_model_size is a multiple of 16", model_size > 0 && model_size % 16 == 0);
    DwModel *model = alloc16(model_size), *other = alloc16(model_size);

    /* Model init. */
    unsigned char *raw = alloc16(model_size + 16);
    memset(raw, 0xAB, model_size + 16);
    expect("init: NULL model", dw_model_init(NULL, asset_a, len_a), DW_E_NULL);
    expect("init: NULL asset", dw_model_init((DwModel *)raw, NULL, len_a), DW_E_NULL);
    expect("init: misaligned model memory", dw_model_init((DwModel *)(raw + 4), asset_a, len_a),
           DW_E_STORAGE_MISALIGNED);
    expect("init: truncated asset", dw_model_init((DwModel *)raw, asset_a, len_a - 1),
           DW_E_TRUNCATED);
    uint8_t *shifted = malloc(len_a + 16);
    uint8_t *odd = shifted + (16 - ((uintptr_t)shifted % 16)) % 16 + 1;
    memcpy(odd, asset_a, len_a);
    expect("init: misaligned asset", dw_model_init((DwModel *)raw, odd, len_a), DW_E_MISALIGNED);
    uint8_t *corrupt = alloc16(len_a);
    memcpy(corrupt, asset_a, len_a);
    corrupt[len_a / 2] ^= 0x10;
    expect("init: corrupted asset", dw_model_init((DwModel *)raw, corrupt, len_a),
           DW_E_CHECKSUM_MISMATCH);
    int untouched = 1;
    for (size_t k = 0; k < model_size + 16; k++) untouched &= raw[k] == 0xAB;
    expect_true("refused inits left the model memory untouched", untouched);
    expect_true("an uninitialised model has state size 0 and no outputs",
                dw_state_size((DwModel *)raw) == 0 && dw_output_count((DwModel *)raw) == 0);

    expect("init A", dw_model_init(model, asset_a, len_a), DW_OK);
    expect("init B", dw_model_init(other, asset_b, len_b), DW_OK);

    /* State init. */
    size_t state_size = dw_state_size(model);
    unsigned char *state_raw = alloc16(state_size + 16);
    DwState *state = (DwState *)state_raw;
    expect("state init: NULL state", dw_state_init(model, NULL, state_size), DW_E_NULL);
    expect("state init: NULL model", dw_state_init(NULL, state, state_size), DW_E_NULL);
    expect("state init: short storage", dw_state_init(model, state, state_size - 4),
           DW_E_STORAGE_TOO_SMALL);
    expect("state init: misaligned storage",
           dw_state_init(model, (DwState *)(state_raw + 8), state_size), DW_E_STORAGE_MISALIGNED);
    expect("state init", dw_state_init(model, state, state_size), DW_OK);
    size_t other_size = dw_state_size(other);
    DwState *other_state = alloc16(other_size);
    expect("state init B", dw_state_init(other, other_state, other_size), DW_OK);

    /* Steps. One good step first, so the state is not at rest. */
    size_t n = dw_output_count(model);
    size_t out_len = 3 * n;
    float *u = calloc(out_len + 1, sizeof(float));
    const float g[3] = {0.0f, -9.81f, 0.0f};
    expect("step", dw_step(model, state, 0.01f, g, NULL, 0, u, out_len), DW_OK);
    unsigned char *state_before = malloc(state_size);
    float *u_before = malloc(out_len * sizeof(float));
    memcpy(state_before, state, state_size);
    memcpy(u_before, u, out_len * sizeof(float));
    const float nan_g[3] = {0.0f, NAN, 0.0f};
    const float inf_g[3] = {INFINITY, 0.0f, 0.0f};
    float *forces = calloc(7, sizeof(float));
    unsigned char *zeroed = alloc16(state_size);
    memset(zeroed, 0, state_size);

    struct {
        const char *what;
        int32_t got, want;
    } cases[] = {
        {"step: NULL model", dw_step(NULL, state, 0.01f, g, NULL, 0, u, out_len), DW_E_NULL},
        {"step: NULL state", dw_step(model, NULL, 0.01f, g, NULL, 0, u, out_len), DW_E_NULL},
        {"step: NULL acceleration", dw_step(model, state, 0.01f, NULL, NULL, 0, u, out_len),
         DW_E_NULL},
        {"step: NULL forces with a length", dw_step(model, state, 0.01f, g, NULL, 3, u, out_len),
         DW_E_NULL},
        {"step: NULL displacements", dw_step(model, state, 0.01f, g, NULL, 0, NULL, out_len),
         DW_E_NULL},
        {"step: short displacements", dw_step(model, state, 0.01f, g, NULL, 0, u, out_len - 3),
         DW_E_OUTPUT_LENGTH},
        {"step: long displacements", dw_step(model, state, 0.01f, g, NULL, 0, u, out_len + 1),
         DW_E_OUTPUT_LENGTH},
        {"step: short forces", dw_step(model, state, 0.01f, g, forces, 7, u, out_len),
         DW_E_FORCE_LENGTH},
        {"step: dt = 0", dw_step(model, state, 0.0f, g, NULL, 0, u, out_len), DW_E_BAD_TIME_STEP},
        {"step: dt < 0", dw_step(model, state, -0.01f, g, NULL, 0, u, out_len),
         DW_E_BAD_TIME_STEP},
        {"step: dt NaN", dw_step(model, state, NAN, g, NULL, 0, u, out_len), DW_E_BAD_TIME_STEP},
        {"step: NaN load", dw_step(model, state, 0.01f, nan_g, NULL, 0, u, out_len),
         DW_E_NON_FINITE_LOAD},
        {"step: infinite load", dw_step(model, state, 0.01f, inf_g, NULL, 0, u, out_len),
         DW_E_NON_FINITE_LOAD},
        {"step: misaligned state",
         dw_step(model, (DwState *)(state_raw + 4), 0.01f, g, NULL, 0, u, out_len),
         DW_E_STORAGE_MISALIGNED},
        {"step: misaligned displacements",
         dw_step(model, state, 0.01f, g, NULL, 0, (float *)((char *)u + 2), out_len),
         DW_E_STORAGE_MISALIGNED},
        {"step: a state of another model",
         dw_step(model, other_state, 0.01f, g, NULL, 0, u, out_len), DW_E_WRONG_MODEL},
        {"step: a state never initialised",
         dw_step(model, (DwState *)zeroed, 0.01f, g, NULL, 0, u, out_len), DW_E_BAD_STATE},
        {"step: uninitialised model", dw_step((DwModel *)raw, state, 0.01f, g, NULL, 0, u, out_len),
         DW_E_NOT_INITIALIZED},
        {"step: displacements inside the state",
         dw_step(model, state, 0.01f, g, NULL, 0, (float *)state_raw, out_len), DW_E_OVERLAP},
    };
    for (size_t k = 0; k < sizeof cases / sizeof cases[0]; k++)
        expect(cases[k].what, cases[k].got, cases[k].want);
    expect_true("refused steps left the state unchanged",
                memcmp(state_before, state, state_size) == 0);
    expect_true("refused steps left the displacements unchanged",
                memcmp(u_before, u, out_len * sizeof(float)) == 0);

    /* Positions. */
    float *positions = malloc((3 * n + 8) * sizeof(float));
    expect("positions: stride 2", dw_positions(model, u, out_len, positions, 2, n), DW_E_STRIDE);
    expect("positions: wrong count", dw_positions(model, u, out_len, positions, 3, n - 1),
           DW_E_LENGTH);
    expect("positions: short displacements",
           dw_positions(model, u, out_len - 1, positions, 3, n), DW_E_OUTPUT_LENGTH);
    expect("positions: NULL positions", dw_positions(model, u, out_len, NULL, 3, n), DW_E_NULL);
    expect("positions", dw_positions(model, u, out_len, positions, 3, n), DW_OK);

    /* Every code has a description; an unknown one too. */
    expect_true("error strings are never NULL",
                dw_error_string(DW_E_NULL) != NULL && dw_error_string(12345) != NULL &&
                    strlen(dw_error_string(DW_OK)) > 0);

    printf("%d failures\n", failures);
    free(positions);
    free(forces);
    free(zeroed);
    free(u_before);
    free(state_before);
    free(u);
    free(other_state);
    free(state_raw);
    free(corrupt);
    free(shifted);
    free(raw);
    free(other);
    free(model);
    free(asset_b);
    free(asset_a);
    return failures == 0 ? 0 : 1;
}
