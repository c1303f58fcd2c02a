// Checkpoint files: encoding, decoding with every length checked, identity checks.
#include "io/checkpoint.hpp"
#include "io/hash.hpp"

#include <cstdint>
#include <cstring>
#include <string>
#include <utility>
#include <type_traits>
#include <vector>

#include <nlohmann/json.hpp>

#include "io/atomic_file.hpp"
#include "io/config_io.hpp"
#include "io/provenance.hpp"

namespace kelvin {
namespace {

constexpr char k_magic[8] = {'K', 'E', 'L', 'V', 'C', 'K', 'P', 'T'};
constexpr std::uint32_t k_byte_order = 0x01020304u;
constexpr std::size_t k_header = 8 + 4 + 4 + 8 + 8;
constexpr std::uintmax_t k_max_file = std::uintmax_t(16) << 30;

// size_t and long are the 64-bit std::uint64_t and std::int64_t on every supported platform.
static_assert(std::is_same_v<std::size_t, std::uint64_t> && std::is_same_v<long, std::int64_t>,
              "checkpoints assume LP64");

// The writer and the reader share one description of each record (fields() below), so a field
// cannot be written and not read back. Both take non-const references; the writer only reads.
template <class A> void fields(A& a, Particles& p);
template <class A> void fields(A& a, Ring& r);
template <class A> void fields(A& a, Tracers& t);
template <class A> void fields(A& a, DiagRow& d);
template <class A> void fields(A& a, NoiseRow& n);
template <class A> void fields(A& a, CirculationRow& c);
template <class A> void fields(A& a, LoopRow& l);
template <class A> void fields(A& a, LoopPv& l);
template <class A> void fields(A& a, PvSample& s);
template <class A> void fields(A& a, PatchPvRow& r);
template <class A> void fields(A& a, PatchPvSample& s);
template <class A> void fields(A& a, Snapshot& s);
template <class A> void fields(A& a, std::vector<double>& v);

class Writer {
 public:
  std::string bytes;
  void raw(const void* p, std::size_t n) { bytes.append(static_cast<const char*>(p), n); }
  void operator()(double& x) { raw(&x, sizeof x); }  // the raw IEEE-754 bits
  void operator()(std::uint64_t& x) { raw(&x, sizeof x); }
  void operator()(std::int64_t& x) { raw(&x, sizeof x); }
  void operator()(int& x) {
    std::int64_t v = x;
    (*this)(v);
  }
  void operator()(std::string& s) {
    std::uint64_t n = s.size();
    (*this)(n);
    raw(s.data(), s.size());
  }
  void operator()(std::vector<double>& v) {
    std::uint64_t n = v.size();
    (*this)(n);
    raw(v.data(), v.size() * sizeof(double));
  }
  void operator()(std::vector<std::uint64_t>& v) {
    std::uint64_t n = v.size();
    (*this)(n);
    raw(v.data(), v.size() * sizeof(std::uint64_t));
  }
  template <class T> void operator()(std::vector<T>& v) {
    std::uint64_t n = v.size();
    (*this)(n);
    for (T& e : v) fields(*this, e);
  }
};

class Reader {
 public:
  Reader(std::string_view b, std::string source) : b_(b), source_(std::move(source)) {}
  void raw(void* p, std::size_t n) {
    if (n > b_.size() - pos_) fail("it ends inside its data");
    if (n) std::memcpy(p, b_.data() + pos_, n);
    pos_ += n;
  }
  void operator()(double& x) { raw(&x, sizeof x); }
  void operator()(std::uint64_t& x) { raw(&x, sizeof x); }
  void operator()(std::int64_t& x) { raw(&x, sizeof x); }
  void operator()(int& x) {
    std::int64_t v;
    (*this)(v);
    if (v < INT32_MIN || v > INT32_MAX) fail("an integer field is out of range");
    x = static_cast<int>(v);
  }
  // An element count, checked against what is left (each element takes at least elem bytes).
  std::uint64_t count(std::size_t elem) {
    std::uint64_t n;
    (*this)(n);
    if (n > (b_.size() - pos_) / elem) fail("an array length exceeds the file");
    return n;
  }
  void operator()(std::string& s) {
    s.resize(count(1));
    raw(s.data(), s.size());
  }
  void operator()(std::vector<double>& v) {
    v.resize(count(sizeof(double)));
    raw(v.data(), v.size() * sizeof(double));
  }
  void operator()(std::vector<std::uint64_t>& v) {
    v.resize(count(sizeof(std::uint64_t)));
    raw(v.data(), v.size() * sizeof(std::uint64_t));
  }
  template <class T> void operator()(std::vector<T>& v) {
    v.resize(count(8));  // every record holds at least one 8-byte field
    for (T& e : v) fields(*this, e);
  }
  bool at_end() const { return pos_ == b_.size(); }
  [[noreturn]] void fail(const std::string& why) const {
    throw CheckpointError(source_ + ": corrupt checkpoint: " + why + " (at byte " + std::to_string(k_header + pos_) +
                          "); delete it and run without --restart");
  }

 private:
  std::string_view b_;
  std::size_t pos_ = 0;
  std::string source_;
};

template <class A> void fields(A& a, Particles& p) {
  a(p.x);
  a(p.y);
  a(p.u);
  a(p.v);
  a(p.m);
  a(p.id);
}
template <class A> void fields(A& a, Ring& r) {
  a(r.offset);
  a(r.M);
  a(r.sample_M);
}
template <class A> void fields(A& a, Tracers& t) {
  fields(a, t.p);
  a(t.rings);
}
template <class A> void fields(A& a, DiagRow& d) {
  a(d.t);
  a(d.mass);
  a(d.kinetic);
  a(d.potential);
  a(d.energy);
  a(d.energy_rel_error);
  a(d.px);
  a(d.py);
  a(d.angular);
  a(d.energy_abs_max);
}
template <class A> void fields(A& a, NoiseRow& n) {
  a(n.t);
  a(n.noise_energy);
  a(n.kinetic);
}
template <class A> void fields(A& a, CirculationRow& c) {
  a(c.t);
  a(c.ring);
  a(c.M);
  a(c.circulation);
  a(c.rel_error);
  a(c.abs_sum);
  for (auto& v : c.other) {
    a(v.circulation);
    a(v.rel_error);
    a(v.abs_sum);
  }
}
template <class A> void fields(A& a, LoopRow& l) {
  a(l.t);
  a(l.ring);
  a(l.M);
  a(l.length);
  a(l.area);
  a(l.max_turning);
  a(l.max_segment_dx);
}
template <class A> void fields(A& a, LoopPv& l) {
  a(l.ring);
  a(l.M);
  a(l.circulation);
  a(l.area);
  a(l.particle_sum);
  a(l.particle_sum_now);
  a(l.grid_sum);
  a(l.grid_zeta);
  a(l.grid_area);
  a(l.stokes_particles);
  a(l.stokes_grid);
  a(l.stokes_grid_split);
  a(l.inside);
  a(l.inside_change);
  a(l.grid_inside);
}
template <class A> void fields(A& a, PvSample& s) {
  a(s.t);
  a(s.revolutions);
  a(s.q_background);
  a(s.q_scale);
  a(s.q_min);
  a(s.q_max);
  a(s.h_min);
  a(s.drift_rms);
  a(s.drift_max);
  a(s.drift_rms_abs);
  a(s.drift_max_abs);
  a(s.q2_particles);
  a(s.q2_grid);
  a(s.q3_particles);
  a(s.q3_grid);
  a(s.qa2_particles);
  a(s.qa2_grid);
  a(s.q2_particles_rel);
  a(s.q2_grid_rel);
  a(s.q3_particles_rel);
  a(s.q3_grid_rel);
  a(s.qa2_particles_rel);
  a(s.qa2_grid_rel);
  a(s.loops);
}
template <class A> void fields(A& a, PatchPvRow& r) {
  a(r.t);
  a(r.revolutions);
  a(r.cells);
  a(r.da);
  a(r.boundary_circulation);
  a(r.cells_circulation);
  a(r.closure_abs_sum);
  a(r.q_background);
  a(r.q_scale);
  a(r.q_min);
  a(r.q_max);
  a(r.drift_rms);
  a(r.drift_max);
  a(r.drift_rms_abs);
  a(r.drift_max_abs);
  a(r.jacobian_min);
  a(r.jacobian_max);
  a(r.folded);
  a(r.q2);
  a(r.q3);
  a(r.qa2);
  a(r.q2_rel);
  a(r.q3_rel);
  a(r.qa2_rel);
  a(r.depth_scale);
  a(r.depth_diff_mean);
  a(r.depth_diff_rms);
  a(r.depth_diff_max);
}
template <class A> void fields(A& a, PatchPvSample& s) {
  a(s.t);
  a(s.rows);
  a(s.finest.circulation);
  a(s.finest.jacobian);
  a(s.finest.h);
  a(s.finest.hbar);
  a(s.finest.q);
  a(s.finest.dq);
}
template <class A> void fields(A& a, Snapshot& s) {
  a(s.t);
  a(s.revolutions);
  a(s.n);
  a(s.x0);
  a(s.y0);
  a(s.L);
  a(s.h);
  a(s.u);
  a(s.v);
  a(s.zeta);
  a(s.q);
  fields(a, s.particles);
  a(s.particle_q);
  fields(a, s.tracers);
}
template <class A> void fields(A& a, std::vector<double>& v) { a(v); }
template <class A> void identity_fields(A& a, CheckpointIdentity& id) {
  a(id.config_hash);
  a(id.config_json);
  a(id.binary_hash);
  a(id.commit);
  a(id.threads);
}
template <class A> void state_fields(A& a, RunState& s) {
  a(s.step);
  fields(a, s.massive);
  // Tracers: positions and velocities; the rings are rebuilt from the configuration.
  a(s.tracers.p.x);
  a(s.tracers.p.y);
  a(s.tracers.p.u);
  a(s.tracers.p.v);
  a(s.energy0);
  a(s.mass0);
  a(s.circulation0);
  a(s.pv_q0);
  a(s.snapshot_q0);
  RunRecord& r = s.record;
  a(r.available_energy);
  a(r.max_energy_rel_error);
  a(r.resolution_length);
  a(r.n_particles);
  a(r.n_tracers);
  a(r.steps);
  a(r.diagnostics);
  a(r.circulation);
  a(r.loops);
  a(r.pv);
  a(r.snapshots);
  a(r.noise);
  a(r.patch_pv);
  a(r.sph_noise);
}

// "/time/dt" -> "time.dt", "/rings/0/M" -> "rings[0].M"
std::string dotted(const std::string& pointer) {
  std::string out;
  std::size_t i = 1;
  while (i <= pointer.size()) {
    std::size_t j = pointer.find('/', i);
    if (j == std::string::npos) j = pointer.size();
    const std::string part = pointer.substr(i, j - i);
    if (!part.empty() && part.find_first_not_of("0123456789") == std::string::npos)
      out += "[" + part + "]";
    else
      out += (out.empty() ? "" : ".") + part;
    i = j + 1;
  }
  return out;
}

std::string value_at(const nlohmann::json& j, const std::string& pointer) {
  try {
    const auto& v = j.at(nlohmann::json::json_pointer(pointer));
    return v.dump();
  } catch (const std::exception&) { return "(absent)"; }
}

}  // namespace

CheckpointIdentity checkpoint_identity(const RunConfig& cfg) {
  CheckpointIdentity id;
  id.config_hash = config_hash(cfg);
  id.config_json = config_to_json(cfg).dump();
  id.binary_hash = executable_hash();
  const Provenance prov = collect_provenance({});
  id.commit = prov.commit;
  id.threads = prov.threads;
  return id;
}

std::string encode_checkpoint(const RunState& state, const CheckpointIdentity& id) {
  Writer w;
  identity_fields(w, const_cast<CheckpointIdentity&>(id));
  state_fields(w, const_cast<RunState&>(state));
  std::string out(k_magic, sizeof k_magic);
  auto put = [&](const auto& x) { out.append(reinterpret_cast<const char*>(&x), sizeof x); };
  put(checkpoint_format_version);
  put(k_byte_order);
  put(static_cast<std::uint64_t>(w.bytes.size()));
  put(fnv1a64(w.bytes));
  out += w.bytes;
  return out;
}

Checkpoint decode_checkpoint(std::string_view bytes, const std::string& source) {
  auto fail = [&](const std::string& why) -> void {
    throw CheckpointError(source + ": " + why + "; delete it and run without --restart");
  };
  if (bytes.size() < k_header) {
    if (bytes.size() < sizeof k_magic || std::memcmp(bytes.data(), k_magic, sizeof k_magic) != 0)
      fail("not a kelvin checkpoint (no KELVCKPT header)");
    fail("truncated checkpoint: " + std::to_string(bytes.size()) + " bytes, shorter than its header");
  }
  if (std::memcmp(bytes.data(), k_magic, sizeof k_magic) != 0) fail("not a kelvin checkpoint (no KELVCKPT header)");
  std::uint32_t version = 0, order = 0;
  std::uint64_t length = 0, sum = 0;
  std::memcpy(&version, bytes.data() + 8, 4);
  std::memcpy(&order, bytes.data() + 12, 4);
  std::memcpy(&length, bytes.data() + 16, 8);
  std::memcpy(&sum, bytes.data() + 24, 8);
  if (order != k_byte_order) fail("the checkpoint was written on a machine of the other byte order");
  if (version != checkpoint_format_version)
    fail("checkpoint format version " + std::to_string(version) + "; this kelvin reads version " +
         std::to_string(checkpoint_format_version));
  const std::string_view payload = bytes.substr(k_header);
  if (payload.size() != length)
    fail((payload.size() < length ? "truncated checkpoint: " : "corrupt checkpoint: ") + std::to_string(bytes.size()) +
         " bytes where the header announces " + std::to_string(k_header + length));
  if (fnv1a64(payload) != sum) fail("corrupt checkpoint: its checksum does not match its contents");
  Reader r(payload, source);
  Checkpoint c;
  identity_fields(r, c.identity);
  state_fields(r, c.state);
  if (!r.at_end()) r.fail("data after the last record");
  return c;
}

Checkpoint read_checkpoint(const std::filesystem::path& file) {
  std::string bytes;
  try {
    bytes = read_regular_file(file, "checkpoint", k_max_file);
  } catch (const std::runtime_error& e) { throw CheckpointError(e.what()); }
  return decode_checkpoint(bytes, file.string());
}

void check_checkpoint_identity(const CheckpointIdentity& stored, const CheckpointIdentity& current,
                               const std::string& source) {
  if (stored.config_json != current.config_json || stored.config_hash != current.config_hash) {
    std::string what;
    try {
      const auto a = nlohmann::json::parse(stored.config_json), b = nlohmann::json::parse(current.config_json);
      const auto patch = nlohmann::json::diff(a, b);
      int shown = 0;
      for (const auto& op : patch) {
        const std::string ptr = op.at("path").get<std::string>();
        if (shown++ == 6) {
          what += "; ...";
          break;
        }
        what += (what.empty() ? "" : "; ") + dotted(ptr) + " = " + value_at(a, ptr) + " in the checkpoint, " +
                value_at(b, ptr) + " in this case";
      }
    } catch (const std::exception&) { what = "the stored configuration cannot be read"; }
    throw CheckpointError(
        source + ": the checkpoint was written for another configuration (config hash " + stored.config_hash +
        ", this case " + current.config_hash + "): " + what +
        "; restart with the case file and --set options of the interrupted run, or run without --restart");
  }
  if (stored.binary_hash != current.binary_hash)
    throw CheckpointError(source + ": the checkpoint was written by another kelvin binary (content hash " +
                          stored.binary_hash + ", commit " + stored.commit + "; this binary " + current.binary_hash +
                          ", commit " + current.commit +
                          "): a restart is bitwise exact only with the same binary; use it, or run without --restart");
  if (stored.threads != current.threads)
    throw CheckpointError(source + ": the checkpoint was written with " + std::to_string(stored.threads) +
                          " threads, this run has " + std::to_string(current.threads) +
                          " (results are bitwise reproducible only for one thread count; set OMP_NUM_THREADS=" +
                          std::to_string(stored.threads) + ")");
}

}  // namespace kelvin
