/*
 * deepwarp.h: the C ABI of the DeepWarp runtime (package deepwarp-ffi).
 *
 * One read-only model, borrowed in place from an asset written by `deepwarp build`, shared
 * by any number of instance states; all memory is the caller's. Build the library with
 *     cargo build -p deepwarp-ffi --profile ffi
 * and link target/ffi/libdeepwarp_ffi.a (or libdeepwarp_ffi.so), or install it with
 *     runtime/ffi/install.sh PREFIX
 * and use `pkg-config --cflags --libs deepwarp` or CMake's find_package(deepwarp) (targets
 * deepwarp::deepwarp, shared, and deepwarp::deepwarp_static). Example:
 * runtime/ffi/examples/step.c.
 *
 * Start: dw_version() against DW_ABI_VERSION; dw_model_init over the asset's bytes; one
 * dw_prepared_init per model (what every instance shares: the network's weights widened to
 * f32); then per instance dw_shared_state_init against that prepared (or dw_state_init, a
 * state that keeps its own copy of the prepared words: more bytes, nothing shared). Each
 * frame: dw_step per instance, or its stages dw_project, dw_integrate, dw_reconstruct over
 * the stored nodes and dw_reconstruct_correct over the output nodes, the last two by node
 * ranges; then dw_positions or dw_render_positions and dw_render_normals into vertex buffers.
 *
 * Every call checks its pointers for NULL and alignment, its lengths and node ranges against
 * the model, and that the buffers it writes overlap nothing else it is given or reaches. A
 * refused call returns a negative DW_E_* code and changes nothing. The functions do not
 * allocate, do not block and never unwind. A DwModel and a DwPrepared may be read by several
 * threads at once; a DwState by one thread at a time.
 */
#ifndef DEEPWARP_H
#define DEEPWARP_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* The ABI version: major in the high 16 bits, minor in the low. A program built against this
 * header runs with a library whose dw_version() reports an abi of the same major and at least
 * this minor: abi >> 16 == DW_ABI_VERSION_MAJOR && abi >= DW_ABI_VERSION. */
#define DW_ABI_VERSION_MAJOR 1u
#define DW_ABI_VERSION_MINOR 0u
#define DW_ABI_VERSION ((DW_ABI_VERSION_MAJOR << 16) | DW_ABI_VERSION_MINOR)

/* Opaque; caller-allocated, dw_model_size() bytes, 16-byte aligned. */
typedef struct DwModel DwModel;
/* Opaque; caller-allocated, dw_prepared_size(model) bytes, 16-byte aligned; one per model,
 * read by every state made against it. */
typedef struct DwPrepared DwPrepared;
/* Opaque; caller-allocated, 16-byte aligned, one per instance: dw_shared_state_size(model)
 * bytes for a state made against a DwPrepared, dw_state_size(model) for one that keeps its
 * own copy of the prepared words. */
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
#define DW_E_STORAGE_MISALIGNED      (-65) /* model, prepared or state memory not 16-byte aligned, or a float or u32 buffer not 4-byte aligned */
#define DW_E_NOT_INITIALIZED         (-66) /* model memory was not written by dw_model_init */
#define DW_E_LENGTH                  (-67) /* a count or length does not match the model */
#define DW_E_OVERLAP                 (-68) /* a buffer the call writes overlaps another it is given */
#define DW_E_UNKNOWN                 (-127) /* an error this ABI version has no code for */

/* Writes the ABI version (DW_ABI_VERSION of the header the library was built with) into
 * *abi and the asset format version the library reads (an asset's u16 at bytes 4..6) into
 * *asset_format, each unless NULL. */
int32_t dw_version(uint32_t *abi, uint32_t *asset_format);

/* Bytes a DwModel needs. */
size_t dw_model_size(void);

/* Validates the asset asset[0 .. asset_len) (16-byte aligned) and writes a model borrowing it:
 * zero-copy, so the asset must outlive the model and stay unchanged. */
int32_t dw_model_init(DwModel *model, const uint8_t *asset, size_t asset_len);

/* Bytes of the DwPrepared of `model`; 0 for a NULL or uninitialised model. */
size_t dw_prepared_size(const DwModel *model);

/* Builds what every instance of `model` shares into prepared[0 .. size), once per model. It is
 * only read afterwards and must outlive, unchanged, every state made against it. */
int32_t dw_prepared_init(const DwModel *model, DwPrepared *prepared, size_t size);

/* Bytes one DwState of `model` made against a DwPrepared needs; 0 for a NULL or
 * uninitialised model. */
size_t dw_shared_state_size(const DwModel *model);

/* Puts the instance in state[0 .. state_size) at rest, borrowing `prepared` (written by
 * dw_prepared_init for this model, else DW_E_WRONG_PREPARED). Every call taking a DwState
 * works on it. */
int32_t dw_shared_state_init(const DwModel *model, const DwPrepared *prepared, DwState *state,
                             size_t state_size);

/* Bytes one DwState of `model` that keeps its own copy of the prepared words needs; 0 for a
 * NULL or uninitialised model. */
size_t dw_state_size(const DwModel *model);

/* Puts the instance in state[0 .. state_size) at rest, with its own prepared words. */
int32_t dw_state_init(const DwModel *model, DwState *state, size_t state_size);

/* Output nodes of `model` (3 displacement floats each); 0 for a NULL or uninitialised model. */
size_t dw_output_count(const DwModel *model);

/* Stored nodes of `model` (3 node-force floats each); 0 for a NULL or uninitialised model. */
size_t dw_stored_count(const DwModel *model);

/* 1 if states of `model` keep the linear displacement of every stored node (warping or a
 * network): dw_reconstruct over all stored nodes must then precede dw_reconstruct_correct.
 * 0 if not, or for a NULL or uninitialised model. */
int32_t dw_keeps_linear_displacements(const DwModel *model);

/* One step of dt seconds under the uniform acceleration[3] (gravity, mesh units / s^2) plus,
 * unless node_forces_len is 0 (node_forces may then be NULL), forces on the asset's stored
 * nodes, 3 per stored node. Writes 3 displacements per output node into displacements
 * (displacements_len = 3 * dw_output_count(model)): the corrected u with a network, else the
 * linear modal one. On error neither the state nor displacements changes. */
int32_t dw_step(const DwModel *model, DwState *state, float dt,
                const float acceleration[3], const float *node_forces, size_t node_forces_len,
                float *displacements, size_t displacements_len);

/* dw_step in stages, bit for bit the same when called in this order:
 *     dw_project(model, state, acceleration, node_forces, node_forces_len, force, r);
 *     dw_integrate(model, state, dt, force, r);
 *     dw_reconstruct(model, state, 0, dw_stored_count(model));     (ranges may split it)
 *     dw_reconstruct_correct(model, state, 0, n, displacements, 3 * n);  (likewise)
 * r = dw_mode_count(model), n = dw_output_count(model). Node ranges are [first, end); one
 * reversed, past the nodes or not matching its buffer is DW_E_NODE_RANGE; a modal buffer not
 * r long is DW_E_FORCE_MODES. Like every call on one DwState, the range calls of one state
 * run one at a time (different states may run on different threads). */

/* Stage 1: the load (as dw_step's) to the modal force, r floats into force. Also updates the
 * state's cache of the load's features (with a network). */
int32_t dw_project(const DwModel *model, DwState *state, const float acceleration[3],
                   const float *node_forces, size_t node_forces_len, float *force,
                   size_t force_len);

/* Stage 2: one Newmark step of dt seconds of every mode under the modal force (r floats). */
int32_t dw_integrate(const DwModel *model, DwState *state, float dt, const float *force,
                     size_t force_len);

/* Stage 3a: the linear displacement of the stored nodes [first, end) into the state, from the
 * last dw_integrate. A valid range does nothing when dw_keeps_linear_displacements is 0. */
int32_t dw_reconstruct(const DwModel *model, DwState *state, size_t first, size_t end);

/* Stage 3b: the displacements of the output nodes [first, end), corrected with a network, into
 * out (out_len = 3 * (end - first)); only those floats are written. Reads the state only. */
int32_t dw_reconstruct_correct(const DwModel *model, DwState *state, size_t first, size_t end,
                               float *out, size_t out_len);

/* The modal state. r = dw_mode_count(model) (0 for a NULL or uninitialised model); each
 * buffer below is r floats (len = r). A state's bytes may also be copied as they are
 * (memcpy of its dw_state_size or dw_shared_state_size bytes) to save and restore it
 * exactly; a copy of a shared state borrows the same DwPrepared. */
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

/* Back to rest, as its init left it. */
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

/* Unit normal of each render vertex at the render positions `positions` (as
 * dw_render_positions wrote them, stride_floats apart), vertex v's at
 * normals[v * normal_stride_floats]: the area-weighted sum of its triangles' normals,
 * normalised; (0, 0, 0) for a vertex of no triangle or a degenerate sum. The other floats of
 * normals are left untouched. count = dw_render_vertex_count(model), both strides >= 3; each
 * buffer holds (count - 1) * stride + 3 floats of its stride. The buffers must not overlap
 * (DW_E_OVERLAP): for positions and normals in one interleaved vertex buffer, pass a copy of
 * the positions. */
int32_t dw_render_normals(const DwModel *model, const float *positions, size_t stride_floats,
                          float *normals, size_t normal_stride_floats, size_t count);

/* A static description of `code`; never NULL. */
const char *dw_error_string(int32_t code);

#ifdef __cplusplus
}
#endif

#endif /* DEEPWARP_H */
