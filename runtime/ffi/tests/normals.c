/*
 * normals.c: the render mesh's normals through the C ABI.
 *
 *     normals RENDER_ASSET.dwa PLAIN_ASSET.dwa STEPS DT
 *
 * Steps the render asset STEPS times under gravity (0, -9.81, 0), writes the render positions
 * into an interleaved buffer of 8 floats per vertex (position, normal, uv) with
 * dw_render_positions, copies them out, and writes each vertex's normal into the same buffer
 * with dw_render_normals; prints every vertex as an OBJ `v` line and its normal as a `vn`
 * line. Checks on the way (to stderr; exit 1 on a failure): the uv floats are untouched, and
 * the refusals (an asset without a render mesh, a wrong count, a short stride, NULL,
 * positions overlapping the normals) return their codes and write nothing.
 */
#include "deepwarp.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static int failures = 0;

static void expect(const char *what, int32_t got, int32_t want) {
    if (got != want) {
        fprintf(stderr, "FAIL %s: got %d (%s), want %d\n", what, (int)got, dw_error_string(got),
                (int)want);
        failures++;
    }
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
    if (argc < 5) {
        fprintf(stderr, "usage: normals RENDER_ASSET.dwa PLAIN_ASSET.dwa STEPS DT\n");
        return 2;
    }
    int steps = atoi(argv[3]);
    float dt = (float)atof(argv[4]);
    size_t len = 0, plain_len = 0;
    uint8_t *asset = read_asset(argv[1], &len), *plain_asset = read_asset(argv[2], &plain_len);
    if (!asset || !plain_asset) {
        fprintf(stderr, "normals: cannot read the assets\n");
        return 2;
    }
    DwModel *model = alloc16(dw_model_size()), *plain = alloc16(dw_model_size());
    expect("init", dw_model_init(model, asset, len), DW_OK);
    expect("init plain", dw_model_init(plain, plain_asset, plain_len), DW_OK);
    size_t prepared_size = dw_prepared_size(model), state_size = dw_shared_state_size(model);
    DwPrepared *prepared = alloc16(prepared_size);
    DwState *state = alloc16(state_size);
    expect("prepared", dw_prepared_init(model, prepared, prepared_size), DW_OK);
    expect("state", dw_shared_state_init(model, prepared, state, state_size), DW_OK);

    size_t n = dw_output_count(model), vertices = dw_render_vertex_count(model);
    if (vertices == 0) {
        fprintf(stderr, "FAIL the render asset has no render mesh\n");
        return 1;
    }
    float *u = calloc(3 * n, sizeof(float));
    const float g[3] = {0.0f, -9.81f, 0.0f};
    for (int s = 0; s < steps; s++)
        expect("step", dw_step(model, state, dt, g, NULL, 0, u, 3 * n), DW_OK);

    const size_t stride = 8;
    float *buffer = malloc(vertices * stride * sizeof(float));
    for (size_t k = 0; k < vertices * stride; k++) buffer[k] = 0.25f;
    expect("render positions", dw_render_positions(model, u, 3 * n, buffer, stride, vertices),
           DW_OK);
    float *xyz = malloc(3 * vertices * sizeof(float));
    for (size_t v = 0; v < vertices; v++)
        memcpy(xyz + 3 * v, buffer + v * stride, 3 * sizeof(float));

    float *copy = malloc(vertices * stride * sizeof(float));
    memcpy(copy, buffer, vertices * stride * sizeof(float));
    float *normals = buffer + 3;
    expect("no render mesh", dw_render_normals(plain, xyz, 3, normals, stride, vertices),
           DW_E_NO_RENDER_MESH);
    expect("wrong count", dw_render_normals(model, xyz, 3, normals, stride, vertices - 1),
           DW_E_LENGTH);
    expect("short stride", dw_render_normals(model, xyz, 2, normals, stride, vertices),
           DW_E_STRIDE);
    expect("short normal stride", dw_render_normals(model, xyz, 3, normals, 2, vertices),
           DW_E_STRIDE);
    expect("NULL normals", dw_render_normals(model, xyz, 3, NULL, stride, vertices), DW_E_NULL);
    expect("NULL positions", dw_render_normals(model, NULL, 3, normals, stride, vertices),
           DW_E_NULL);
    expect("positions and normals in one buffer",
           dw_render_normals(model, buffer, stride, normals, stride, vertices), DW_E_OVERLAP);
    if (memcmp(buffer, copy, vertices * stride * sizeof(float)) != 0) {
        fprintf(stderr, "FAIL a refused call wrote into the buffer\n");
        failures++;
    }
    expect("render normals", dw_render_normals(model, xyz, 3, normals, stride, vertices), DW_OK);
    for (size_t v = 0; v < vertices; v++) {
        if (memcmp(buffer + v * stride, xyz + 3 * v, 3 * sizeof(float)) != 0 ||
            buffer[v * stride + 6] != 0.25f || buffer[v * stride + 7] != 0.25f) {
            fprintf(stderr, "FAIL vertex %zu: a position or uv float was overwritten\n", v);
            failures++;
            break;
        }
    }
    for (size_t v = 0; v < vertices; v++) {
        const float *p = buffer + v * stride;
        printf("v %.9g %.9g %.9g\n", (double)p[0], (double)p[1], (double)p[2]);
        printf("vn %.9g %.9g %.9g\n", (double)p[3], (double)p[4], (double)p[5]);
    }
    free(copy);
    free(xyz);
    free(buffer);
    free(u);
    free(state);
    free(prepared);
    free(plain);
    free(model);
    free(plain_asset);
    free(asset);
    if (failures) fprintf(stderr, "%d failures\n", failures);
    return failures == 0 ? 0 : 1;
}
