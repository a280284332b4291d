/*
 * deepwarp.h: the C ABI of the DeepWarp runtime (package deepwarp-ffi).
 *
 * One read-only model, borrowed in place from an asset written by `deepwarp build`, shared
 * by any number of instance states; all memory is the caller's. Build the library with
 *     cargo build -p deepwarp-ffi --profile ffi
 * and link target/ffi/libdeepwarp_ffi.a (or libdeepwarp_ffi.so). Example:
 * runtime/ffi/examples/step.c.
 *
 * Every call checks its pointers for NULL and alignment, its lengths against the model, and
 * that the buffers it writes overlap nothing else it is given. A refused call returns a
 * negative DW_E_* code and changes nothing. The functions do not allocate, do not block and
 * never unwind. A DwModel may be read by several threads at once; a DwState by one thread at
 * a time.
 */
#ifndef DEEPWARP_H
#define DEEPWARP_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* Opaque; caller-allocated, dw_model_size() bytes, 16-byte aligned. */
typedef struct DwModel DwModel;
/* Opaque; caller-allocated, dw_state_size(model) bytes, 16-byte aligned; one per instance. */
typedef struct DwState DwState;

/* Return codes: 0 for success; -1 .. -31 the asset's (LoadError), -32 .. -63 the step's
 * (StepError), -64 and below the boundary's own. dw_error_string names each. */
#define DW_OK                        (0) /* success */
#define DW_E_TRUNCATED               (-1) /* asset is truncated */
#define DW_E_TRAILING_BYTES          (-2) /* asset has trailing bytes */
#define DW_E_BAD_MAGIC               (-3) /* not a DeepWarp asset (bad magic) */
#define DW_E_UNSUPPORTED_VERSION     (-4) /* asset format version is not supported */
#define DW_E_CHECKSUM_MISMATCH       (-5) /* asset checksum mismatch (corrupted) */
#define DW_E_BAD_HEADER              (-6) /* asset header is malformed */
#define DW_E_UNSUPPORTED_FLAGS       (-7) /* asset uses unknown feature flags */
#define DW_E_FEATURE_DISABLED        (-8) /* asset needs a runtime feature this build left out */
#define DW_E_BAD_COUNTS              (-9) /* asset counts are inconsistent */
#define DW_E_STORAGE_TOO_SMALL       (-10) /* state storage is too small */
#define DW_E_INDEX_OUT_OF_RANGE      (-11) /* index out of range in an asset section */
#define DW_E_NON_FINITE              (-12) /* non-finite value in an asset section */
#define DW_E_NEGATIVE                (-13) /* negative value in an asset section */
#define DW_E_BAD_STENCIL             (-14) /* gradient stencil is malformed */
#define DW_E_BAD_NETWORK             (-15) /* embedded correction network is invalid */
#define DW_E_MISALIGNED              (-16) /* asset bytes are not 16-byte aligned */
#define DW_E_BAD_SECTION_TABLE       (-17) /* asset section table is inconsistent */
#define DW_E_UNSUPPORTED_SECTION     (-18) /* asset section kind is not supported */
#define DW_E_MISSING_SECTION         (-19) /* asset lacks a section it needs */
#define DW_E_UNSUPPORTED_PRECISION   (-20) /* asset mode-row precision is not supported */
#define DW_E_BAD_STATE               (-21) /* state memory does not hold a state (not initialised, or overwritten) */
#define DW_E_BIG_ENDIAN_TARGET       (-22) /* assets are borrowed in place only on little-endian targets */
#define DW_E_WEIGHT_SUM              (-23) /* render-mesh weights of a vertex do not sum to 1 */
#define DW_E_WRONG_PREPARED          (-24) /* prepared data was built for another model */
#define DW_E_BAD_TIME_STEP           (-32) /* time step must be finite and positive */
#define DW_E_NON_FINITE_LOAD         (-33) /* load is not finite */
#define DW_E_ZERO_DIRECTION          (-34) /* uniform field direction has zero length */
#define DW_E_ZERO_AXIS               (-35) /* circular field axis has zero length */
#define DW_E_FORCE_LENGTH            (-36) /* node force length is not 0 or 3 x stored nodes */
#define DW_E_OUTPUT_LENGTH           (-37) /* displacement length is not 3 x output nodes */
#define DW_E_STATE_LENGTH            (-38) /* state length is not the mode count */
#define DW_E_OVERFLOW                (-39) /* step result overflows f32 */
#define DW_E_WRONG_MODEL             (-40) /* state belongs to another model */
#define DW_E_STRIDE                  (-41) /* vertex stride is below 3 floats */
#define DW_E_POSITIONS_LENGTH        (-42) /* positions buffer is too short for its vertices */
#define DW_E_NO_RENDER_MESH          (-43) /* the model has no render mesh */
#define DW_E_NODE_RANGE              (-44) /* node range reversed, out of bounds or not matching its buffer */
#define DW_E_FORCE_MODES             (-45) /* modal force length is not the mode count */
#define DW_E_NULL                    (-64) /* a required pointer is NULL */
#define DW_E_STORAGE_MISALIGNED      (-65) /* model or state memory not 16-byte aligned, or a float buffer not 4-byte aligned */
#define DW_E_NOT_INITIALIZED         (-66) /* model memory was not written by dw_model_init */
#define DW_E_LENGTH                  (-67) /* a count or length does not match the model */
#define DW_E_OVERLAP                 (-68) /* a buffer the call writes overlaps another it is given */
#define DW_E_UNKNOWN                 (-127) /* an error this ABI version has no code for */

/* Bytes a DwModel needs. */
size_t dw_model_size(void);

/* Validates the asset asset[0 .. asset_len) (16-byte aligned) and writes a model borrowing it:
 * zero-copy, so the asset must outlive the model and stay unchanged. */
int32_t dw_model_init(DwModel *model, const uint8_t *asset, size_t asset_len);

/* Bytes one DwState of `model` needs; 0 for a NULL or uninitialised model. */
size_t dw_state_size(const DwModel *model);

/* Puts the instance in state[0 .. state_size) at rest. */
int32_t dw_state_init(const DwModel *model, DwState *state, size_t state_size);

/* Output nodes of `model` (3 displacement floats each); 0 for a NULL or uninitialised model. */
size_t dw_output_count(const DwModel *model);

/* One step of dt seconds under the uniform acceleration[3] (gravity, mesh units / s^2) plus,
 * unless node_forces_len is 0 (node_forces may then be NULL), forces on the asset's stored
 * nodes, 3 per stored node. Writes 3 displacements per output node into displacements
 * (displacements_len = 3 * dw_output_count(model)): the corrected u with a network, else the
 * linear modal one. On error neither the state nor displacements changes. */
int32_t dw_step(const DwModel *model, DwState *state, float dt,
                const float acceleration[3], const float *node_forces, size_t node_forces_len,
                float *displacements, size_t displacements_len);

/* The modal state. r = dw_mode_count(model) (0 for a NULL or uninitialised model); each
 * buffer below is r floats (len = r). A state's bytes may also be copied as they are
 * (memcpy of dw_state_size bytes) to save and restore it exactly. */
size_t dw_mode_count(const DwModel *model);

/* Copies q, dq/dt and d2q/dt2 of `state` into whichever of the three buffers is not NULL.
 * Reads the state only. */
int32_t dw_modal_state(const DwModel *model, const DwState *state, float *q,
                       float *velocities, float *accelerations, size_t len);

/* Replaces q, dq/dt and d2q/dt2 (none may be NULL), e.g. to start from a given pose; the
 * warping follows the new q. With a period correction the velocities are those of unit
 * modal masses, as at rest. */
int32_t dw_set_modal_state(const DwModel *model, DwState *state, const float *q,
                           const float *velocities, const float *accelerations, size_t len);

/* Back to rest, as dw_state_init left it. */
int32_t dw_reset(const DwModel *model, DwState *state);

/* The modal masses mu_j the last step used: all 1 without a period correction (`deepwarp
 * build --period-correction`), at rest and after dw_set_modal_state. Reads the state only. */
int32_t dw_modal_masses(const DwModel *model, const DwState *state, float *masses, size_t len);

/* The modal energy 1/2 sum mu_j qdot_j^2 + 1/2 sum lambda_j q_j^2 of `state` (kinetic plus
 * strain energy of the linear modal body). Reads the state only. */
int32_t dw_modal_energy(const DwModel *model, const DwState *state, float *energy);

/* Rest position + displacement of each output node, node k's x, y, z at
 * positions[k * stride_floats]; the other floats of each vertex are left untouched.
 * count = dw_output_count(model), stride_floats >= 3; positions holds
 * (count - 1) * stride_floats + 3 floats. */
int32_t dw_positions(const DwModel *model, const float *displacements, size_t displacements_len,
                     float *positions, size_t stride_floats, size_t count);

/* Render mesh (an asset built with `deepwarp build --render-mesh FILE.obj`): its vertices are
 * embedded in the simulation mesh and follow the output nodes. 0 / NULL without one. */
size_t dw_render_vertex_count(const DwModel *model);
size_t dw_render_triangle_count(const DwModel *model);
/* 3 vertex indices per triangle, counter-clockwise seen from outside; points into the asset. */
const uint32_t *dw_render_triangles(const DwModel *model);

/* Rest position + interpolated displacement of each render vertex, vertex v's x, y, z at
 * out[v * stride_floats], straight into a vertex buffer; the other floats are left untouched.
 * displacements: a step's output (len = 3 * dw_output_count(model)).
 * count = dw_render_vertex_count(model), stride_floats >= 3; out holds
 * (count - 1) * stride_floats + 3 floats. */
int32_t dw_render_positions(const DwModel *model, const float *displacements, size_t len,
                            float *out, size_t stride_floats, size_t count);

/* A static description of `code`; never NULL. */
const char *dw_error_string(int32_t code);

#ifdef __cplusplus
}
#endif

#endif /* DEEPWARP_H */
