/*
 * step.c: two instances of one DeepWarp model, stepped under different gravity.
 *
 *     cargo build -p deepwarp-ffi --profile ffi
 *     cc -std=c11 -O2 -I runtime/ffi/include runtime/ffi/examples/step.c \
 *        target/ffi/libdeepwarp_ffi.a -o step
 *     ./step fixtures/assets/beam-neo-hookean.dwa 100 0.01
 *
 * Reads the asset into a 16-byte-aligned buffer, initialises one model over it (zero copy)
 * and two states, steps state A under gravity (0, -9.81, 0) and state B under (0, 0, -4),
 * and prints the mean displacement of the tip (the output nodes at the largest rest x)
 * after each step:
 *
 *     tip x>=<threshold> nodes <count>
 *     A <t> <ux> <uy> <uz>
 *     B <t> <ux> <uy> <uz>
 */
#include "deepwarp.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* Rounds n up to a multiple of 16, as aligned_alloc wants. */
static size_t round16(size_t n) { return (n + 15) / 16 * 16; }

static void *alloc16(size_t n) { return aligned_alloc(16, round16(n == 0 ? 1 : n)); }

static int fail(const char *what, int32_t code) {
    fprintf(stderr, "step: %s: %s (%d)\n", what, dw_error_string(code), (int)code);
    return 1;
}

/* The whole file at `path` in 16-byte-aligned memory, or NULL. */
static uint8_t *read_asset(const char *path, size_t *len) {
    FILE *f = fopen(path, "rb");
    if (!f) return NULL;
    uint8_t *bytes = NULL;
    if (fseek(f, 0, SEEK_END) == 0) {
        long n = ftell(f);
        if (n > 0 && fseek(f, 0, SEEK_SET) == 0) {
            bytes = alloc16((size_t)n);
            if (bytes && fread(bytes, 1, (size_t)n, f) != (size_t)n) {
                free(bytes);
                bytes = NULL;
            }
            *len = (size_t)n;
        }
    }
    fclose(f);
    return bytes;
}

/* Mean of the displacements of the `count` output nodes listed in `tip`. */
static void tip_mean(const float *u, const size_t *tip, size_t count, double mean[3]) {
    mean[0] = mean[1] = mean[2] = 0.0;
    for (size_t k = 0; k < count; k++)
        for (int c = 0; c < 3; c++) mean[c] += (double)u[3 * tip[k] + c] / (double)count;
}

int main(int argc, char **argv) {
    if (argc < 2) {
        fprintf(stderr, "usage: step ASSET.dwa [STEPS] [DT]\n");
        return 2;
    }
    int steps = argc > 2 ? atoi(argv[2]) : 100;
    double seconds = argc > 3 ? atof(argv[3]) : 0.01;
    float dt = (float)seconds;

    size_t asset_len = 0;
    uint8_t *asset = read_asset(argv[1], &asset_len);
    if (!asset) {
        fprintf(stderr, "step: cannot read %s\n", argv[1]);
        return 1;
    }

    /* One model, shared; it borrows `asset`, which must outlive it. */
    DwModel *model = alloc16(dw_model_size());
    int32_t rc = dw_model_init(model, asset, asset_len);
    if (rc != DW_OK) return fail(argv[1], rc);

    /* Two instances. */
    size_t state_size = dw_state_size(model);
    DwState *a = alloc16(state_size), *b = alloc16(state_size);
    if ((rc = dw_state_init(model, a, state_size)) != DW_OK) return fail("state A", rc);
    if ((rc = dw_state_init(model, b, state_size)) != DW_OK) return fail("state B", rc);

    /* Rest positions: rest + a zero displacement. */
    size_t n = dw_output_count(model);
    float *u = calloc(3 * n, sizeof(float));
    float *rest = malloc(3 * n * sizeof(float));
    size_t *tip = malloc(n * sizeof(size_t));
    if ((rc = dw_positions(model, u, 3 * n, rest, 3, n)) != DW_OK) return fail("positions", rc);
    float x_min = rest[0], x_max = rest[0];
    for (size_t k = 0; k < n; k++) {
        if (rest[3 * k] < x_min) x_min = rest[3 * k];
        if (rest[3 * k] > x_max) x_max = rest[3 * k];
    }
    float threshold = x_max - 1e-3f * (x_max - x_min);
    size_t tips = 0;
    for (size_t k = 0; k < n; k++)
        if (rest[3 * k] >= threshold) tip[tips++] = k;
    printf("tip x>=%.9g nodes %zu\n", (double)threshold, tips);

    const float gravity[2][3] = {{0.0f, -9.81f, 0.0f}, {0.0f, 0.0f, -4.0f}};
    DwState *states[2] = {a, b};
    const char *names[2] = {"A", "B"};
    for (int step = 1; step <= steps; step++) {
        for (int s = 0; s < 2; s++) {
            rc = dw_step(model, states[s], dt, gravity[s], NULL, 0, u, 3 * n);
            if (rc != DW_OK) return fail("dw_step", rc);
            double mean[3];
            tip_mean(u, tip, tips, mean);
            printf("%s %.9g %.9g %.9g %.9g\n", names[s], step * seconds, mean[0],
                   mean[1], mean[2]);
        }
    }

    free(tip);
    free(rest);
    free(u);
    free(b);
    free(a);
    free(model);
    free(asset);
    return 0;
}
