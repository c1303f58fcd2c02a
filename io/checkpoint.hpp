#pragma once
// Checkpoint and restart of one run: the complete RunState (solver/run/run.hpp) in a
// binary file that a later `kelvin run CASE --out DIR --restart` continues from, so that the
// final outputs are bitwise those of an uninterrupted run (wall-clock fields aside).
//
// File layout (DIR/checkpoint.bin, written atomically: temporary + rename):
//   8 bytes   magic "KELVCKPT"
//   u32       format version (checkpoint_format_version)
//   u32       0x01020304 in the writer's byte order (a file from a machine of the other
//             byte order is refused, never misread)
//   u64       payload length in bytes
//   u64       FNV-1a 64 of the payload (corruption and truncation are detected before decoding)
//   payload   identity: config hash, canonical config JSON, binary hash, commit, threads;
//             then the state: step, particles (x, y, u, v, m, id: their order), tracers (x, y, u, v), H(0), mass,
//             C_M(0), q_k(0) of the PV and snapshot grids, and every row recorded so far
//             (diagnostics, circulation, loops, PV samples, snapshots).
// Integers are u64/i64, doubles their raw IEEE-754 bits (no decimal round trip), strings and
// arrays a u64 count then the elements, all in the writer's (little-endian on x86-64) order.
#include <cstdint>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <string_view>

#include "solver/core/config.hpp"
#include "solver/run/run.hpp"

namespace kelvin {

inline constexpr std::uint32_t checkpoint_format_version =
    7;  // 2: particle order (id); 3: energy_abs_max, abs_sum; 4: noise rows; 5: loop quadratures; 6: patch rows, no
        // fixed-PV enstrophies; 7: SPH noise rows
inline constexpr const char* checkpoint_file_name = "checkpoint.bin";

// A checkpoint that cannot be used: missing, unreadable, truncated, corrupt, another format
// version, or written for another configuration or binary. what() is the user-facing message.
class CheckpointError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// What a checkpoint must match to be restarted from.
struct CheckpointIdentity {
  std::string config_hash;  // config_hash(cfg)
  std::string config_json;  // config_to_json(cfg).dump(): canonical, names what differs
  std::string binary_hash;  // executable_hash() (io/provenance.hpp)
  std::string commit;       // for messages only
  int threads = 1;          // results are bitwise reproducible for one thread count
};

// The identity of `cfg` run by this binary.
CheckpointIdentity checkpoint_identity(const RunConfig& cfg);

struct Checkpoint {
  CheckpointIdentity identity;
  RunState state;  // state.record.config is left default: the caller's configuration applies
};

std::string encode_checkpoint(const RunState& state, const CheckpointIdentity& id);
// `source` names the file in messages. Throws CheckpointError.
Checkpoint decode_checkpoint(std::string_view bytes, const std::string& source);
// Read (a regular file, at most 16 GiB) and decode. Throws CheckpointError.
Checkpoint read_checkpoint(const std::filesystem::path& file);

// Throws CheckpointError naming what differs (the configuration keys with both values, or the
// binaries) when `stored` does not match `current`.
void check_checkpoint_identity(const CheckpointIdentity& stored, const CheckpointIdentity& current,
                               const std::string& source);

}  // namespace kelvin
