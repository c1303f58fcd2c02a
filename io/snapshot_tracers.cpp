// One ring's tracer positions from a snapshot NetCDF file (io/snapshot_tracers.hpp).
#include "io/snapshot_tracers.hpp"

#include <netcdf.h>

#include <stdexcept>
#include <string>

namespace kelvin {

namespace {

struct NcFile {
  int id = -1;
  ~NcFile() {
    if (id >= 0) nc_close(id);
  }
};

}  // namespace

SnapshotRing read_snapshot_ring(const std::filesystem::path& file, std::size_t ring) {
  const std::string name = file.string();
  auto check = [&](int status, const std::string& what) {
    if (status != NC_NOERR) throw std::runtime_error(name + ": " + what + ": " + nc_strerror(status));
  };
  NcFile nc;
  check(nc_open(name.c_str(), NC_NOWRITE, &nc.id), "cannot open as a snapshot");
  SnapshotRing out;
  check(nc_get_att_double(nc.id, NC_GLOBAL, "time", &out.t), "global attribute time");
  int dim = -1;
  if (nc_inq_dimid(nc.id, "ring", &dim) != NC_NOERR)
    throw std::runtime_error(name + ": the snapshot has no tracer rings (no dimension ring)");
  std::size_t n_rings = 0;
  check(nc_inq_dimlen(nc.id, dim, &n_rings), "dimension ring");
  if (ring >= n_rings)
    throw std::runtime_error(name + ": ring " + std::to_string(ring) + " does not exist (the snapshot has " +
                             std::to_string(n_rings) + " ring(s), 0 to " + std::to_string(n_rings - 1) + ")");
  int var = -1;
  int offset = 0, M = 0;
  check(nc_inq_varid(nc.id, "ring_offset", &var), "variable ring_offset");
  check(nc_get_var1_int(nc.id, var, &ring, &offset), "variable ring_offset");
  check(nc_inq_varid(nc.id, "ring_M", &var), "variable ring_M");
  check(nc_get_var1_int(nc.id, var, &ring, &M), "variable ring_M");
  if (offset < 0 || M < 1) throw std::runtime_error(name + ": ring_offset or ring_M of ring " + std::to_string(ring) + " is invalid");
  const std::size_t start = static_cast<std::size_t>(offset), count = static_cast<std::size_t>(M);
  out.x.resize(count);
  out.y.resize(count);
  check(nc_inq_varid(nc.id, "tracer_x", &var), "variable tracer_x");
  check(nc_get_vara_double(nc.id, var, &start, &count, out.x.data()), "variable tracer_x");
  check(nc_inq_varid(nc.id, "tracer_y", &var), "variable tracer_y");
  check(nc_get_vara_double(nc.id, var, &start, &count, out.y.data()), "variable tracer_y");
  return out;
}

}  // namespace kelvin
