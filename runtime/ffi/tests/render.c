/*
 * render.c: the render mesh through the C ABI.
 *
 *     render RENDER_ASSET.dwa PLAIN_ASSET.dwa STEPS DT
 *
 * Steps the render asset STEPS times under gravity (0, -9.81, 0), writes the render vertices
 * into an interleaved buffer of 8 floats per vertex (position, normal, uv) with
 * dw_render_positions, and prints them as OBJ `v` lines. Checks on the way (to stderr; exit 1
 * on a failure): the other 5 floats of each vertex are untouched, the refusals (an asset
 * without a render mesh, a wrong count, a short stride, NULL) return their codes, and the
 * triangles index the vertices.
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
        fprintf(stderr, "usage: render RENDER_ASSET.dwa PLAIN_ASSET.dwa STEPS DT\n");
        return 2;
    }
    int steps = atoi(argv[3]);
    float dt = (float)atof(argv[4]);
    size_t len = 0, plain_len = 0;
    uint8_t *asset = read_asset(argv[1], &len), *plain_asset = read_asset(argv[2], &plain_len);
    if (!asset || !plain_asset) {
        fprintf(stderr, "render: cannot read the assets\n");
        return 2;
    }
    DwModel *model = alloc16(dw_model_size()), *plain = alloc16(dw_model_size());
    expect("init", dw_model_init(model, asset, len), DW_OK);
    expect("init plain", dw_model_init(plain, plain_asset, plain_len), DW_OK);
    size_t state_size = dw_state_size(model);
    DwState *state = alloc16(state_size);
    expect("state", dw_state_init(model, state, state_size), DW_OK);

    size_t n = dw_output_count(model), vertices = dw_render_vertex_count(model);
    size_t triangles = dw_render_triangle_count(model);
    const uint32_t *tri = dw_render_triangles(model);
    if (vertices == 0 || triangles == 0 || !tri) {
        fprintf(stderr, "FAIL the render asset has no render mesh\n");
        return 1;
    }
    for (size_t k = 0; k < 3 * triangles; k++)
        if (tri[k] >= vertices) {
            fprintf(stderr, "FAIL triangle index %u of %zu vertices\n", tri[k], vertices);
            failures++;
            break;
        }
    if (dw_render_vertex_count(plain) != 0 || dw_render_triangles(plain) != NULL) {
        fprintf(stderr, "FAIL the plain asset reports a render mesh\n");
        failures++;
    }

    float *u = calloc(3 * n, sizeof(float));
    const float g[3] = {0.0f, -9.81f, 0.0f};
    for (int s = 0; s < steps; s++)
        expect("step", dw_step(model, state, dt, g, NULL, 0, u, 3 * n), DW_OK);

    const size_t stride = 8;
    size_t floats = (vertices - 1) * stride + 3;
    float *buffer = malloc((vertices * stride) * sizeof(float));
    for (size_t k = 0; k < vertices * stride; k++) buffer[k] = 0.25f;
    float *copy = malloc((vertices * stride) * sizeof(float));
    memcpy(copy, buffer, vertices * stride * sizeof(float));

    expect("no render mesh",
           dw_render_positions(plain, u, 3 * dw_output_count(plain), buffer, stride, vertices),
           DW_E_NO_RENDER_MESH);
    expect("wrong count", dw_render_positions(model, u, 3 * n, buffer, stride, vertices - 1),
           DW_E_LENGTH);
    expect("short stride", dw_render_positions(model, u, 3 * n, buffer, 2, vertices), DW_E_STRIDE);
    expect("short displacements",
           dw_render_positions(model, u, 3 * n - 1, buffer, stride, vertices), DW_E_OUTPUT_LENGTH);
    expect("NULL out", dw_render_positions(model, u, 3 * n, NULL, stride, vertices), DW_E_NULL);
    expect("NULL displacements", dw_render_positions(model, NULL, 3 * n, buffer, stride, vertices),
           DW_E_NULL);
    if (memcmp(buffer, copy, vertices * stride * sizeof(float)) != 0) {
        fprintf(stderr, "FAIL a refused call wrote into the buffer\n");
        failures++;
    }
    expect("render positions", dw_render_positions(model, u, 3 * n, buffer, stride, vertices),
           DW_OK);
    for (size_t v = 0; v < vertices; v++)
        for (size_t k = 3; k < stride; k++)
            if (v * stride + k < floats && buffer[v * stride + k] != 0.25f) {
                fprintf(stderr, "FAIL vertex %zu float %zu was overwritten\n", v, k);
                failures++;
                v = vertices;
                break;
            }
    for (size_t v = 0; v < vertices; v++)
        printf("v %.9g %.9g %.9g\n", (double)buffer[v * stride], (double)buffer[v * stride + 1],
               (double)buffer[v * stride + 2]);
    free(copy);
    free(buffer);
    free(u);
    free(state);
    free(plain);
    free(model);
    free(plain_asset);
    free(asset);
    if (failures) fprintf(stderr, "%d failures\n", failures);
    return failures == 0 ? 0 : 1;
}
