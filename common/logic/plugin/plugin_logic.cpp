// The plug-in adapter: dlopen, the ABI checks, the file's SHA-256 and the
// C <-> C++ conversion of one update (plugin_logic.hpp). The only file of the
// simulation library that touches libdl.
#include "logic/plugin/plugin_logic.hpp"

#include <dlfcn.h>
#include <limits.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <openssl/evp.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iterator>
#include <map>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <vector>

#include <cafarm/logic_plugin.h>

#include "core/validation.hpp"   // number_text
#include "evaluation/digest.hpp"  // hex_text
#include "host/host.hpp"          // the envelope a flown command must keep

namespace cafarm {

namespace {

[[noreturn]] void fail(const std::string& path, const std::string& what) {
  throw std::runtime_error("plug-in " + path + ": " + what);
}

// A loaded plug-in: the process's own copy of the file (a memfd), so that the
// file being rewritten in place under a running worker cannot change or
// truncate the mapped code (issue 26, item 8: that was a SIGBUS).
struct Library {
  std::string path, sha256;
  std::string load_name;  // /proc/self/fd/<fd> of the copy, dlopen's name for it
  int fd = -1;
  void* handle = nullptr;
  const cafarm_logic_plugin* table = nullptr;
  ~Library() {
    if (handle != nullptr) dlclose(handle);
    // An object that stays resident (C++ unique symbols) keeps its name: its
    // descriptor stays open so no later copy gets the same /proc/self/fd name.
    if (void* still = fd >= 0 ? dlopen(load_name.c_str(), RTLD_NOW | RTLD_NOLOAD) : nullptr; still != nullptr) {
      dlclose(still);
      return;
    }
    if (fd >= 0) close(fd);
  }
};

// What identifies the file's contents without reading it: a replaced or
// rewritten file changes at least one of these.
struct FileIdentity {
  dev_t device = 0;
  ino_t inode = 0;
  off_t size = 0;
  long mtime_s = 0, mtime_ns = 0, ctime_s = 0, ctime_ns = 0;
  bool operator==(const FileIdentity&) const = default;
};

FileIdentity identity_of(const std::string& path) {
  struct stat st {};
  if (stat(path.c_str(), &st) != 0) fail(path, std::string("cannot read the file: ") + std::strerror(errno));
  if (!S_ISREG(st.st_mode)) fail(path, "not a regular file");
  return FileIdentity{st.st_dev, st.st_ino, st.st_size, st.st_mtim.tv_sec, st.st_mtim.tv_nsec, st.st_ctim.tv_sec,
                      st.st_ctim.tv_nsec};
}

std::string sha256_of(const std::string& bytes) {
  unsigned char md[EVP_MAX_MD_SIZE];
  unsigned int length = 0;
  if (EVP_Digest(bytes.data(), bytes.size(), md, &length, EVP_sha256(), nullptr) != 1)
    throw std::runtime_error("cannot compute SHA-256");
  return hex_text(md, length);
}

std::string read_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) fail(path, std::string("cannot read the file: ") + std::strerror(errno));
  std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) fail(path, "reading the file failed");
  return bytes;
}

// Loads the bytes read from `path` (which hash to `sha256`) from a copy of
// this process's own: the code that runs is the code that was hashed.
std::shared_ptr<Library> open_library(const std::string& path, const std::string& bytes, const std::string& sha256) {
  auto lib = std::make_shared<Library>();
  lib->path = path;
  lib->sha256 = sha256;
  lib->fd = memfd_create(("cafarm-plugin-" + sha256.substr(0, 12)).c_str(), MFD_CLOEXEC);
  if (lib->fd < 0) fail(path, std::string("cannot make a private copy (memfd_create): ") + std::strerror(errno));
  for (std::size_t written = 0; written < bytes.size();) {
    const ssize_t n = write(lib->fd, bytes.data() + written, bytes.size() - written);
    if (n < 0) fail(path, std::string("cannot make a private copy: ") + std::strerror(errno));
    written += static_cast<std::size_t>(n);
  }
  lib->load_name = "/proc/self/fd/" + std::to_string(lib->fd);
  dlerror();
  lib->handle = dlopen(lib->load_name.c_str(), RTLD_NOW | RTLD_LOCAL);
  if (lib->handle == nullptr) {
    const char* e = dlerror();
    fail(path, std::string("dlopen failed: ") + (e != nullptr ? e : "unknown error"));
  }
  void* entry = dlsym(lib->handle, CAFARM_LOGIC_PLUGIN_ENTRY_SYMBOL);
  if (entry == nullptr)
    fail(path, std::string("missing symbol ") + CAFARM_LOGIC_PLUGIN_ENTRY_SYMBOL +
                   " (a plug-in exports it as extern \"C\" with default visibility, cafarm/logic_plugin.h)");
  cafarm_logic_plugin_entry_fn entry_fn = nullptr;
  static_assert(sizeof entry_fn == sizeof entry);
  std::memcpy(&entry_fn, &entry, sizeof entry_fn);  // object to function pointer, as POSIX dlsym allows
  lib->table = entry_fn();
  const cafarm_logic_plugin* t = lib->table;
  if (t == nullptr) fail(path, std::string(CAFARM_LOGIC_PLUGIN_ENTRY_SYMBOL) + "() returned no table");
  if (t->abi_version != CAFARM_LOGIC_PLUGIN_ABI_VERSION)
    fail(path, "built against plug-in ABI version " + std::to_string(t->abi_version) + ", this cafarm speaks version " +
                   std::to_string(CAFARM_LOGIC_PLUGIN_ABI_VERSION) + ": rebuild it against this cafarm's cafarm/logic_plugin.h");
  if (t->struct_size != sizeof(cafarm_logic_plugin))
    fail(path, "its function table has " + std::to_string(t->struct_size) + " bytes, ABI version " +
                   std::to_string(CAFARM_LOGIC_PLUGIN_ABI_VERSION) + " has " + std::to_string(sizeof(cafarm_logic_plugin)));
  for (const auto& [fn, name] : {std::pair{reinterpret_cast<const void*>(t->create), "create"},
                                 {reinterpret_cast<const void*>(t->update_period_s), "update_period_s"},
                                 {reinterpret_cast<const void*>(t->update), "update"},
                                 {reinterpret_cast<const void*>(t->destroy), "destroy"},
                                 {reinterpret_cast<const void*>(t->last_error), "last_error"}})
    if (fn == nullptr) fail(path, std::string("its function table has no ") + name + "()");
  return lib;
}

// One entry per plug-in path this process has used.
struct CacheEntry {
  FileIdentity identity;
  std::string sha256;
  std::shared_ptr<Library> library;  // null until a job with its hash loads it
};

std::mutex cache_mutex;
std::map<std::string, CacheEntry>& cache() {
  static std::map<std::string, CacheEntry> entries;
  return entries;
}

// The directories a worker was started with (--plugin-dir), each resolved;
// none set: every path is allowed.
std::optional<std::vector<std::string>>& allowed_directories() {
  static std::optional<std::vector<std::string>> dirs;
  return dirs;
}

std::string resolved(const std::string& path) {
  char buffer[PATH_MAX];
  if (realpath(path.c_str(), buffer) == nullptr) fail(path, std::string("cannot resolve the path: ") + std::strerror(errno));
  return buffer;
}

// `path` resolved (symbolic links and ".." followed), refused unless it lies in an allowed directory.
std::string allowed_file(const std::string& path) {
  const auto& dirs = allowed_directories();
  if (!dirs) return path;
  auto rule = [&] {
    std::string list;
    for (const std::string& d : *dirs) list += (list.empty() ? "" : ", ") + d;
    return " (this worker loads plug-ins only from the directories it was started with, --plugin-dir: " +
           (list.empty() ? std::string("none given") : list) + "; docs/plugins.md)";
  };
  std::string file;
  try {
    file = resolved(path);
  } catch (const std::runtime_error& e) {
    throw std::runtime_error(e.what() + rule());
  }
  for (const std::string& d : *dirs)
    if (file.size() > d.size() && file.compare(0, d.size(), d) == 0 && (d == "/" || file[d.size()] == '/')) return file;
  fail(path, "refused: " + file + " is not in a plug-in directory of this worker" + rule());
}

// The loaded library of `path`, its hash checked against `expected_sha256` (if given).
std::shared_ptr<Library> acquire(const std::string& path, const std::string& expected_sha256) {
  const std::lock_guard<std::mutex> lock(cache_mutex);
  const std::string file = allowed_file(path);
  const FileIdentity identity = identity_of(file);
  auto [it, fresh] = cache().try_emplace(path);
  CacheEntry& entry = it->second;
  std::optional<std::string> bytes;
  if (fresh || !(entry.identity == identity)) {
    const bool replaced = !fresh && entry.library != nullptr;
    const std::string old_name = replaced ? entry.library->load_name : std::string();
    entry.library.reset();  // the old build, unloaded once its last instance is gone
    bytes = read_bytes(file);
    entry.sha256 = sha256_of(*bytes);
    entry.identity = identity;
    if (replaced) {
      // An old build that could not be unloaded (C++ unique symbols) would
      // lend the new one its definitions of them.
      if (void* still = dlopen(old_name.c_str(), RTLD_NOW | RTLD_NOLOAD); still != nullptr) {
        dlclose(still);
        fail(path, "the file changed since this process loaded it and the old build is still loaded: restart this "
                   "process to load the new one");
      }
    }
  }
  if (!expected_sha256.empty() && entry.sha256 != expected_sha256)
    fail(path, "SHA-256 mismatch: the campaign expects " + expected_sha256 + ", this host's file has " + entry.sha256 +
                   " (another build of the plug-in; install the campaign's build here, docs/plugins.md)");
  if (entry.library == nullptr) {
    if (!bytes) bytes = read_bytes(file);
    // The bytes loaded are the bytes hashed: a file rewritten since the stat above is refused, not loaded unchecked.
    if (const std::string sha = sha256_of(*bytes); sha != entry.sha256) {
      entry = CacheEntry{};
      fail(path, "the file changed while it was read (its SHA-256 is now " + sha + "): try again once it is installed");
    }
    entry.library = open_library(path, *bytes, entry.sha256);
  }
  return entry.library;
}

void check_finite(const Library& lib, double value, const char* field, double time_s) {
  if (!std::isfinite(value))
    fail(lib.path, std::string("update() at t = ") + std::to_string(time_s) + " s returned a non-finite " + field);
}

void check_flag(const Library& lib, std::int32_t value, const char* field, double time_s) {
  if (value != 0 && value != 1)
    fail(lib.path, std::string("update() at t = ") + std::to_string(time_s) + " s returned " + field + " = " +
                       std::to_string(value) + ": allowed 0 or 1");
}

// A command the host autopilot would silently clamp into its envelope
// (host.cpp, HostAircraft::reference) is refused instead, naming the field:
// the commanded airspeed sqrt(Vg^2 + Vv^2) within the reference airspeeds,
// Vv within the vertical-speed protection. A field equal to the nominal
// command's passes: the encounter model may fly slightly outside (a host
// descending at 2300 ft/min, Table 3.7) and a plug-in may pass it through.
void check_envelope(const Library& lib, const cafarm_manoeuvre_command& c, const cafarm_manoeuvre_command& nominal,
                    double time_s) {
  static const HostParams host;  // every campaign flies the thesis's Jetstream 31 (host_registry)
  auto refuse = [&](const std::string& field, double value, const std::string& allowed) {
    fail(lib.path, "update() at t = " + std::to_string(time_s) + " s returned " + field + " = " + number_text(value) +
                       " in a mode other than conflict detection, where the host flies it: outside the host's envelope, "
                       "allowed " + allowed);
  };
  const double lo = host.reference_airspeed_min_mps(), hi = host.reference_airspeed_max_mps();
  const double airspeed = std::hypot(c.ground_speed_mps, c.vertical_speed_mps);
  if (c.ground_speed_mps != nominal.ground_speed_mps && !(c.ground_speed_mps >= 0.0 && airspeed >= lo && airspeed <= hi))
    refuse("command.ground_speed_mps", c.ground_speed_mps,
           ">= 0 with an airspeed sqrt(ground_speed^2 + vertical_speed^2) in [" + number_text(lo) + ", " +
               number_text(hi) + "] m/s (it is " + number_text(airspeed) + " m/s)");
  const double vs_lo = host.protect_vertical_speed_min_mps, vs_hi = host.protect_vertical_speed_max_mps;
  if (c.vertical_speed_mps != nominal.vertical_speed_mps && !(c.vertical_speed_mps >= vs_lo && c.vertical_speed_mps <= vs_hi))
    refuse("command.vertical_speed_mps", c.vertical_speed_mps,
           "[" + number_text(vs_lo) + ", " + number_text(vs_hi) + "] m/s (positive up)");
}

// Hands an instance back to the plug-in that made it.
struct Destroy {
  const cafarm_logic_plugin* table = nullptr;
  void operator()(cafarm_logic* l) const {
    if (table != nullptr) table->destroy(l);
  }
};

class PluginLogic : public CollisionAvoidanceLogic {
 public:
  PluginLogic(std::shared_ptr<Library> library, const std::string& parameters_json) : lib_(std::move(library)) {
    cafarm_logic* instance = lib_->table->create(parameters_json.c_str());
    if (instance == nullptr)
      fail(lib_->path, std::string("create() refused the parameters ") + parameters_json.substr(0, 200) + ": " +
                           error_text(nullptr));
    instance_ = std::unique_ptr<cafarm_logic, Destroy>(instance, Destroy{lib_->table});
    period_s_ = lib_->table->update_period_s(instance);
    if (!(std::isfinite(period_s_) && period_s_ > 0.0 && period_s_ <= 10.0))
      fail(lib_->path, "update_period_s() = " + std::to_string(period_s_) + ": allowed (0, 10] s");
  }

  double update_period_s() const override { return period_s_; }

  LogicOutput update(const LogicInput& in) override {
    cafarm_logic_input c{};
    c.time_s = in.time_s;
    const HostNavigation& h = in.host;
    c.host = {h.position_m.x(),   h.position_m.y(),   h.position_m.z(), h.velocity_mps.x(), h.velocity_mps.y(),
              h.velocity_mps.z(), h.roll_rad,         h.pitch_rad,      h.yaw_rad,          h.airspeed_mps,
              h.flight_path_rad};
    const Track& t = in.track;
    c.track.status = static_cast<std::int32_t>(t.status);
    c.track.in_field_of_regard = t.in_field_of_regard ? 1 : 0;
    c.track.position_north_m = t.position_m.x();
    c.track.position_east_m = t.position_m.y();
    c.track.position_down_m = t.position_m.z();
    c.track.velocity_north_mps = t.velocity_mps.x();
    c.track.velocity_east_mps = t.velocity_mps.y();
    c.track.velocity_down_mps = t.velocity_mps.z();
    c.track.position_sigma_north_m = t.position_sigma_m.x();
    c.track.position_sigma_east_m = t.position_sigma_m.y();
    c.track.position_sigma_down_m = t.position_sigma_m.z();
    c.track.velocity_sigma_north_mps = t.velocity_sigma_mps.x();
    c.track.velocity_sigma_east_mps = t.velocity_sigma_mps.y();
    c.track.velocity_sigma_down_mps = t.velocity_sigma_mps.z();
    c.nominal = {in.nominal.ground_speed_mps, in.nominal.track_rad, in.nominal.vertical_speed_mps};

    cafarm_logic_output o{};
    if (lib_->table->update(instance_.get(), &c, &o) != 0)
      fail(lib_->path, "update() at t = " + std::to_string(in.time_s) + " s failed: " + error_text(instance_.get()));
    // Refused here, with the update that gave it, rather than as an impossible result later.
    const double time_s = in.time_s;
    check_finite(*lib_, o.command.ground_speed_mps, "command.ground_speed_mps", time_s);
    check_finite(*lib_, o.command.track_rad, "command.track_rad", time_s);
    check_finite(*lib_, o.command.vertical_speed_mps, "command.vertical_speed_mps", time_s);
    if (o.mode < CAFARM_MODE_CONFLICT_DETECTION || o.mode > CAFARM_MODE_ESTIMATED_CONFLICT_RESOLUTION)
      fail(lib_->path, "update() at t = " + std::to_string(time_s) + " s returned mode = " + std::to_string(o.mode) +
                           ": allowed 0..3 (CAFARM_MODE_*)");
    if (o.mode != CAFARM_MODE_CONFLICT_DETECTION) check_envelope(*lib_, o.command, c.nominal, time_s);
    check_flag(*lib_, o.alert, "alert", time_s);
    check_flag(*lib_, o.resolving, "resolving", time_s);
    check_flag(*lib_, o.all_cleared, "all_cleared", time_s);
    check_flag(*lib_, o.has_intruder_estimate, "has_intruder_estimate", time_s);
    if (o.conflicts_detected < conflicts_)
      fail(lib_->path, "update() at t = " + std::to_string(time_s) + " s returned conflicts_detected = " +
                           std::to_string(o.conflicts_detected) + ", fewer than the " + std::to_string(conflicts_) +
                           " before: allowed a count that never decreases");
    conflicts_ = o.conflicts_detected;

    LogicOutput out;
    out.command = {o.command.ground_speed_mps, o.command.track_rad, o.command.vertical_speed_mps};
    out.mode = static_cast<LogicMode>(o.mode);
    out.alert = o.alert != 0;
    out.resolving = o.resolving != 0;
    out.conflicts_detected = o.conflicts_detected;
    out.all_cleared = o.all_cleared != 0;
    out.has_intruder_estimate = o.has_intruder_estimate != 0;
    if (out.has_intruder_estimate) {
      out.intruder_position_m = Vec3(o.intruder_position_north_m, o.intruder_position_east_m, o.intruder_position_down_m);
      out.intruder_velocity_mps =
          Vec3(o.intruder_velocity_north_mps, o.intruder_velocity_east_mps, o.intruder_velocity_down_mps);
      if (!(out.intruder_position_m.allFinite() && out.intruder_velocity_mps.allFinite()))
        fail(lib_->path, "update() at t = " + std::to_string(time_s) + " s returned a non-finite intruder estimate");
    }
    return out;
  }

 private:
  std::string error_text(const cafarm_logic* instance) const {
    const char* e = lib_->table->last_error(instance);
    return e != nullptr && *e != '\0' ? std::string(e).substr(0, 1000) : std::string("(no error text)");
  }

  std::shared_ptr<Library> lib_;  // declared first: destroyed after the instance
  std::unique_ptr<cafarm_logic, Destroy> instance_;
  double period_s_ = 0.0;
  std::int32_t conflicts_ = 0;
};

}  // namespace

std::string file_sha256(const std::string& path) { return sha256_of(read_bytes(path)); }

void restrict_plugin_directories(const std::vector<std::string>& directories) {
  std::vector<std::string> dirs;
  for (const std::string& d : directories) {
    struct stat st {};
    if (stat(d.c_str(), &st) != 0 || !S_ISDIR(st.st_mode))
      throw std::runtime_error("--plugin-dir " + d + ": not a directory");
    dirs.push_back(resolved(d));
  }
  const std::lock_guard<std::mutex> lock(cache_mutex);
  allowed_directories() = std::move(dirs);
}

std::unique_ptr<CollisionAvoidanceLogic> make_plugin_logic(const std::string& path, const std::string& parameters_json,
                                                           const std::string& expected_sha256) {
  return std::make_unique<PluginLogic>(acquire(path, expected_sha256), parameters_json);
}

std::string check_plugin(const std::string& path, const std::string& parameters_json) {
  std::shared_ptr<Library> lib = acquire(path, "");
  PluginLogic probe(lib, parameters_json);
  return lib->sha256;
}

}  // namespace cafarm
