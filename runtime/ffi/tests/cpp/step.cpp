// step.cpp: one DeepWarp model from C++, through the installed package.
//
//     step_shared ASSET.dwa STEPS DT
//
// Checks the library's ABI version against the header's, loads the asset, prepares the model
// once, steps a state made against that prepared and an inline state under gravity
// (0, -9.81, 0), and checks that the two agree bit for bit; prints the tip's mean
// displacement per step as the C example does:
//
//     tip x>=<threshold> nodes <count>
//     A <t> <ux> <uy> <uz>
//
// Exits 1 (with a line on stderr) if anything fails.
#include "deepwarp.h"

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iterator>
#include <memory>
#include <new>
#include <stdexcept>
#include <string>
#include <vector>

namespace {

// 16-byte-aligned memory of `n` bytes, freed when the owner goes.
struct Free16 {
    void operator()(void *p) const { ::operator delete(p, std::align_val_t(16)); }
};
using Memory = std::unique_ptr<void, Free16>;

Memory alloc16(std::size_t n) {
    return Memory(::operator new(n == 0 ? 1 : n, std::align_val_t(16)));
}

void ok(int32_t rc, const char *what) {
    if (rc != DW_OK) throw std::runtime_error(std::string(what) + ": " + dw_error_string(rc));
}

int run(int argc, char **argv) {
    if (argc < 4) {
        std::fprintf(stderr, "usage: step_shared ASSET.dwa STEPS DT\n");
        return 2;
    }
    const int steps = std::atoi(argv[2]);
    const double seconds = std::atof(argv[3]);
    const float dt = static_cast<float>(seconds);

    uint32_t abi = 0, format = 0;
    ok(dw_version(&abi, &format), "dw_version");
    if (abi >> 16 != DW_ABI_VERSION_MAJOR || abi < DW_ABI_VERSION)
        throw std::runtime_error("library ABI " + std::to_string(abi) + ", header " +
                                 std::to_string(DW_ABI_VERSION));

    std::ifstream file(argv[1], std::ios::binary);
    std::vector<char> bytes((std::istreambuf_iterator<char>(file)),
                            std::istreambuf_iterator<char>());
    if (bytes.empty()) throw std::runtime_error(std::string("cannot read ") + argv[1]);
    Memory asset = alloc16(bytes.size());
    std::memcpy(asset.get(), bytes.data(), bytes.size());

    Memory model_memory = alloc16(dw_model_size());
    auto *model = static_cast<DwModel *>(model_memory.get());
    ok(dw_model_init(model, static_cast<const uint8_t *>(asset.get()), bytes.size()), "model");

    const std::size_t prepared_size = dw_prepared_size(model);
    Memory prepared_memory = alloc16(prepared_size);
    auto *prepared = static_cast<DwPrepared *>(prepared_memory.get());
    ok(dw_prepared_init(model, prepared, prepared_size), "prepared");
    const std::size_t shared_size = dw_shared_state_size(model), inline_size = dw_state_size(model);
    Memory shared_memory = alloc16(shared_size), inline_memory = alloc16(inline_size);
    auto *shared = static_cast<DwState *>(shared_memory.get());
    auto *own = static_cast<DwState *>(inline_memory.get());
    ok(dw_shared_state_init(model, prepared, shared, shared_size), "shared state");
    ok(dw_state_init(model, own, inline_size), "inline state");

    const std::size_t n = dw_output_count(model);
    std::vector<float> u(3 * n, 0.0f), w(3 * n, 0.0f), rest(3 * n);
    ok(dw_positions(model, u.data(), u.size(), rest.data(), 3, n), "positions");
    float x_min = rest[0], x_max = rest[0];
    for (std::size_t k = 0; k < n; k++) {
        x_min = rest[3 * k] < x_min ? rest[3 * k] : x_min;
        x_max = rest[3 * k] > x_max ? rest[3 * k] : x_max;
    }
    const float threshold = x_max - 1e-3f * (x_max - x_min);
    std::vector<std::size_t> tip;
    for (std::size_t k = 0; k < n; k++)
        if (rest[3 * k] >= threshold) tip.push_back(k);
    std::printf("tip x>=%.9g nodes %zu\n", static_cast<double>(threshold), tip.size());

    const float gravity[3] = {0.0f, -9.81f, 0.0f};
    for (int step = 1; step <= steps; step++) {
        ok(dw_step(model, shared, dt, gravity, nullptr, 0, u.data(), u.size()), "step shared");
        ok(dw_step(model, own, dt, gravity, nullptr, 0, w.data(), w.size()), "step inline");
        if (std::memcmp(u.data(), w.data(), u.size() * sizeof(float)) != 0)
            throw std::runtime_error("the shared and the inline state differ");
        double mean[3] = {0.0, 0.0, 0.0};
        for (std::size_t k : tip)
            for (int c = 0; c < 3; c++) mean[c] += static_cast<double>(u[3 * k + c]) / tip.size();
        std::printf("A %.9g %.9g %.9g %.9g\n", step * seconds, mean[0], mean[1], mean[2]);
    }
    return 0;
}

}  // namespace

int main(int argc, char **argv) {
    try {
        return run(argc, argv);
    } catch (const std::exception &e) {
        std::fprintf(stderr, "step_cpp: %s\n", e.what());
        return 1;
    }
}
