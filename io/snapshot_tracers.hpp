#pragma once
// Reading one ring's tracer positions back from a snapshot file (snapshot_<tag>.nc written by
// snapshot_io.hpp: tracer_x, tracer_y unwrapped, ring_offset, ring_M; global attribute time),
// for `kelvin adapt`, which makes an adapted loop density from a pilot run's loops at its
// output times (docs/method.md section 5.2).
#include <cstddef>
#include <filesystem>
#include <vector>

namespace kelvin {

struct SnapshotRing {
  double t = 0;  // the snapshot's time (global attribute "time")
  std::vector<double> x, y;  // the ring's M tracers, unwrapped, in tracer order
};

// Throws std::runtime_error naming the file and what is missing (no tracers, no such ring, a
// variable or attribute absent, a netCDF error).
SnapshotRing read_snapshot_ring(const std::filesystem::path& file, std::size_t ring);

}  // namespace kelvin
