// Launch files: parsing with clear errors, the process spawner/monitor and the per-process host.
#include "alma/runtime/launch.hpp"

#include "alma/runtime/shm.hpp"
#include "alma/runtime/topic_name.hpp"

#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>

extern char** environ;

namespace alma::runtime {

namespace {

std::string Where(const std::string& file, const YAML::Node& node) {
  const YAML::Mark mark = node.Mark();
  return mark.line < 0 ? file : file + ":" + std::to_string(mark.line + 1);
}

void CheckKeys(const YAML::Node& map, const std::set<std::string>& allowed, const std::string& file,
               const std::string& path, std::vector<std::string>& problems) {
  for (auto it = map.begin(); it != map.end(); ++it) {
    const std::string key = it->first.as<std::string>();
    if (allowed.count(key) == 0) {
      std::string list;
      for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
      problems.push_back(Where(file, it->first) + ": unknown key '" + path + key + "' (expected one of: " + list + ")");
    }
  }
}

std::string Directory(const std::string& path) {
  const auto slash = path.rfind('/');
  return slash == std::string::npos ? "." : path.substr(0, slash);
}

// A component or process name: like a ROS 2 node name (letters, digits, '_', not starting with a digit).
std::string NameError(const std::string& name) {
  if (name.empty()) return "must not be empty";
  if (std::isdigit(static_cast<unsigned char>(name[0]))) return "must not start with a digit";
  for (char c : name) {
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_')) {
      return std::string("character '") + c + "' is not allowed (letters, digits and '_')";
    }
  }
  return {};
}

bool ParseComponent(const YAML::Node& node, const std::string& file, const std::string& path,
                    const ComponentRegistry& registry, ComponentSpec& spec, std::vector<std::string>& problems) {
  if (!node.IsMap()) {
    problems.push_back(Where(file, node) + ": key '" + path + "': expected a map {name, type, params}");
    return false;
  }
  CheckKeys(node, {"name", "type", "params", "params_file", "clock"}, file, path + ".", problems);
  if (node["clock"]) {
    const std::string clock = node["clock"].IsScalar() ? node["clock"].Scalar() : "";
    if (clock != "steady" && clock != "sim") {
      problems.push_back(Where(file, node["clock"]) + ": key '" + path + ".clock': expected steady or sim");
    } else {
      spec.clock = clock;
    }
  }
  for (const char* key : {"name", "type"}) {
    if (!node[key] || !node[key].IsScalar()) {
      problems.push_back(Where(file, node) + ": missing required key '" + path + "." + key + "' (a string)");
      return false;
    }
  }
  spec.name = node["name"].Scalar();
  spec.type = node["type"].Scalar();
  const std::string name_error = NameError(spec.name);
  if (!name_error.empty()) {
    problems.push_back(Where(file, node["name"]) + ": key '" + path + ".name': '" + spec.name + "' " + name_error);
  }
  if (registry.Find(spec.type) == nullptr) {
    std::string known;
    for (const auto* t : registry.List()) known += (known.empty() ? "" : ", ") + t->type;
    problems.push_back(Where(file, node["type"]) + ": key '" + path + ".type': unknown component type '" + spec.type +
                       "' (registered: " + (known.empty() ? "none" : known) + ")");
    return false;
  }
  if (node["params"] && node["params_file"]) {
    problems.push_back(Where(file, node) + ": key '" + path + "': give either params or params_file, not both");
    return false;
  }
  if (node["params_file"]) {
    std::string params_path = node["params_file"].Scalar();
    if (!params_path.empty() && params_path[0] != '/') params_path = Directory(file) + "/" + params_path;
    std::ifstream in(params_path);
    if (!in) {
      problems.push_back(Where(file, node["params_file"]) + ": key '" + path + ".params_file': cannot open '" +
                         params_path + "'");
      return false;
    }
    try {
      spec.params = YAML::Load(in);
    } catch (const YAML::Exception& e) {
      problems.push_back(params_path + ":" + std::to_string(e.mark.line + 1) + ": malformed YAML: " + e.msg);
      return false;
    }
    spec.source = params_path;
    spec.key_prefix = "";
  } else {
    spec.params = node["params"] ? node["params"] : YAML::Node();
    spec.source = file;
    spec.key_prefix = path + ".params.";
  }
  // Validate the parameters against the component's schema now, before anything is started.
  try {
    auto component = registry.Create(spec.type, ComponentContext{spec.name, spec.type, nullptr});
    component->ValidateParams(spec.params, spec.source, spec.key_prefix);
  } catch (const ParamError& e) {
    for (const auto& p : e.Problems()) problems.push_back(p);
    return false;
  }
  return true;
}

}  // namespace

LaunchFile LoadLaunchFile(const std::string& path, const ComponentRegistry& registry) {
  std::ifstream in(path);
  if (!in) throw ParamError(path, {path + ": cannot open the launch file"});
  YAML::Node root;
  try {
    root = YAML::Load(in);
  } catch (const YAML::Exception& e) {
    throw ParamError(path, {path + ":" + std::to_string(e.mark.line + 1) + ": malformed YAML: " + e.msg});
  }
  if (!root.IsMap()) throw ParamError(path, {path + ": expected a map with 'processes' and/or 'components'"});
  std::vector<std::string> problems;
  CheckKeys(root, {"transport", "processes", "components"}, path, "", problems);

  LaunchFile launch;
  launch.path = path;
  launch.transport = DefaultTransportConfig();
  if (root["transport"]) {
    ParamSchema schema;
    schema.Int("domain_id").Range(0, 232);
    schema.Bool("shared_memory").Default(true);
    schema.StringList("interfaces").Default(ParamValue(std::vector<std::string>{}));
    schema.StringList("peers").Default(ParamValue(std::vector<std::string>{}));
    schema.Int("max_participants_per_host").Range(1, 120).Default(32);
    schema.String("discovery_server").Default("").Doc("Fast DDS discovery server(s) IP:port[;IP:port]");
    schema.String("security.dir").Default("").Doc("DDS Security directory (alma security init); relative: to this file");
    schema.String("security.identity").Default("").Doc("identity of every process without its own `identity`");
    try {
      const Params p = schema.Validate(root["transport"], path, "transport.");
      if (p.Has("domain_id")) launch.transport.domain_id = p.Get<int>("domain_id");
      launch.transport.shared_memory = p.Get<bool>("shared_memory");
      launch.transport.interfaces = p.Get<std::vector<std::string>>("interfaces");
      launch.transport.peers = p.Get<std::vector<std::string>>("peers");
      launch.transport.max_participants_per_host = static_cast<uint32_t>(p.Get<int>("max_participants_per_host"));
      if (const std::string ds = p.Get<std::string>("discovery_server"); !ds.empty()) {
        launch.transport.discovery_server = ds;
      }
      if (const std::string dir = p.Get<std::string>("security.dir"); !dir.empty()) {
        std::filesystem::path d(dir);
        if (d.is_relative() && !std::filesystem::exists(d)) d = std::filesystem::path(path).parent_path() / d;
        launch.transport.security.dir = d.string();
      }
      if (const std::string id = p.Get<std::string>("security.identity"); !id.empty()) {
        launch.transport.security.identity = id;
      }
    } catch (const ParamError& e) {
      for (const auto& p : e.Problems()) problems.push_back(p);
    }
  }

  std::set<std::string> component_names, process_names;
  auto add_process = [&](LaunchProcess process, const YAML::Node& where) {
    if (!process_names.insert(process.name).second) {
      problems.push_back(Where(path, where) + ": duplicate process name '" + process.name + "'");
    }
    for (const auto& c : process.components) {
      if (!component_names.insert(c.name).second) {
        problems.push_back(Where(path, where) + ": duplicate component name '" + c.name + "'");
      }
    }
    launch.processes.push_back(std::move(process));
  };

  if (const YAML::Node processes = root["processes"]) {
    if (!processes.IsSequence()) {
      problems.push_back(Where(path, processes) + ": key 'processes': expected a list of processes");
    } else {
      for (size_t i = 0; i < processes.size(); ++i) {
        const YAML::Node p = processes[i];
        const std::string ppath = "processes[" + std::to_string(i) + "]";
        if (!p.IsMap()) {
          problems.push_back(Where(path, p) + ": key '" + ppath + "': expected a map {name, components}");
          continue;
        }
        CheckKeys(p, {"name", "realtime", "identity", "components"}, path, ppath + ".", problems);
        LaunchProcess process;
        if (!p["name"] || !p["name"].IsScalar()) {
          problems.push_back(Where(path, p) + ": missing required key '" + ppath + ".name' (a string)");
          continue;
        }
        process.name = p["name"].Scalar();
        const std::string name_error = NameError(process.name);
        if (!name_error.empty()) {
          problems.push_back(Where(path, p["name"]) + ": key '" + ppath + ".name': '" + process.name + "' " +
                             name_error);
        }
        if (p["realtime"] && p["realtime"].IsMap()) {  // {priority, cpu, lock_memory, one_thread}
          ParamSchema rt;
          rt.Int("priority").Range(1, 99).Default(50).Doc("SCHED_FIFO priority");
          rt.Int("cpu").Min(-1).Default(-1).Doc("CPU affinity (-1: none)");
          rt.Bool("lock_memory").Default(false).Doc("mlockall");
          rt.Bool("one_thread").Default(false).Doc("step every component of the process in one thread");
          try {
            const Params v = rt.Validate(p["realtime"], path, ppath + ".realtime.");
            process.realtime = true;
            process.rt.priority = v.Get<int>("priority");
            process.rt.cpu = v.Get<int>("cpu");
            process.rt.lock_memory = v.Get<bool>("lock_memory");
            process.rt.one_thread = v.Get<bool>("one_thread");
          } catch (const ParamError& e) {
            for (const auto& problem : e.Problems()) problems.push_back(problem);
          }
        } else if (p["realtime"]) {
          const std::string v = p["realtime"].Scalar();
          if (v != "true" && v != "false") {
            problems.push_back(Where(path, p["realtime"]) + ": key '" + ppath +
                               ".realtime': expected a bool (true/false) or a map {priority, cpu, lock_memory, "
                               "one_thread}, got '" + v + "'");
          }
          process.realtime = v == "true";
        }
        if (p["identity"]) process.identity = p["identity"].Scalar();
        const YAML::Node components = p["components"];
        if (!components || !components.IsSequence() || components.size() == 0) {
          problems.push_back(Where(path, p) + ": key '" + ppath + ".components': expected a non-empty list");
          continue;
        }
        for (size_t j = 0; j < components.size(); ++j) {
          ComponentSpec spec;
          if (ParseComponent(components[j], path, ppath + ".components[" + std::to_string(j) + "]", registry, spec,
                             problems)) {
            process.components.push_back(std::move(spec));
          }
        }
        add_process(std::move(process), p);
      }
    }
  }
  if (const YAML::Node components = root["components"]) {
    if (!components.IsSequence()) {
      problems.push_back(Where(path, components) + ": key 'components': expected a list of components");
    } else {
      for (size_t j = 0; j < components.size(); ++j) {
        ComponentSpec spec;
        if (ParseComponent(components[j], path, "components[" + std::to_string(j) + "]", registry, spec, problems)) {
          LaunchProcess process;
          process.name = spec.name;
          process.components.push_back(std::move(spec));
          add_process(std::move(process), components[j]);
        }
      }
    }
  }
  if (problems.empty() && launch.processes.empty()) {
    problems.push_back(path + ": no components (expected 'processes' or 'components')");
  }
  if (problems.empty() && launch.transport.security.Enabled()) {
    for (const auto& process : launch.processes) {  // every identity's files exist (clear error before any start)
      try {
        SecurityFilesFor(SecurityForProcess(launch, process.name));
      } catch (const std::invalid_argument& e) {
        problems.push_back(path + ": process '" + process.name + "': " + e.what());
      }
    }
  }
  if (!problems.empty()) throw ParamError(path, problems);
  return launch;
}

SecurityConfig SecurityForProcess(const LaunchFile& launch, const std::string& process_name) {
  SecurityConfig security = launch.transport.security;
  for (const auto& p : launch.processes) {
    if (p.name != process_name) continue;
    if (!p.identity.empty()) security.identity = p.identity;
    else if (security.identity.empty()) security.identity = p.name;
  }
  return security;
}

int RunLaunchProcess(const LaunchFile& launch, const std::string& process_name, double duration_s) {
  BlockTerminationSignals();
  std::vector<const LaunchProcess*> selected;
  bool realtime = false;
  RealtimeOptions rt;
  for (const auto& p : launch.processes) {
    if (process_name.empty() || p.name == process_name) {
      selected.push_back(&p);
      realtime = realtime || p.realtime;
      if (p.rt.priority > rt.priority || p.rt.one_thread) rt = p.rt;
    }
  }
  if (selected.empty()) {
    std::fprintf(stderr, "alma launch: no process '%s' in %s\n", process_name.c_str(), launch.path.c_str());
    return 2;
  }
  int rc = 0;
  {
    TransportConfig transport = launch.transport;
    if (transport.security.Enabled()) transport.security = SecurityForProcess(launch, process_name);
    Participant participant(process_name.empty() ? "alma_composed" : process_name, transport);
    ComponentHost::Options options;
    options.realtime = realtime;
    options.rt = rt;
    options.lockstep_names.clear();  // each process with `clock: sim` components answers the lockstep sim by name
    for (const auto* p : selected) {
      for (const auto& spec : p->components) {
        if (spec.clock == "sim") {
          options.lockstep_names.push_back(p->name);
          break;
        }
      }
    }
    ComponentHost host(participant, ComponentRegistry::Global(), options);
    for (const auto* p : selected) {
      for (const auto& spec : p->components) host.Add(spec);
    }
    host.Start();
    const auto start = std::chrono::steady_clock::now();
    while (true) {
      if (WaitForTerminationSignal(100) != 0) break;
      if (host.AllStopped()) break;
      if (duration_s > 0 &&
          std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() >= duration_s) {
        break;
      }
    }
    host.RequestStop();
    host.Join();
    rc = host.AnyFailed() ? 1 : 0;
  }
  return rc;
}

namespace {
struct Child {
  std::string process;
  pid_t pid = -1;
  bool running = false;
  int exit_code = 0;
};

pid_t Spawn(const std::vector<std::string>& args) {
  std::vector<char*> argv;
  for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  posix_spawnattr_t attr;
  posix_spawnattr_init(&attr);
  sigset_t empty, defaults;
  sigemptyset(&empty);
  sigemptyset(&defaults);
  sigaddset(&defaults, SIGINT);
  sigaddset(&defaults, SIGTERM);
  posix_spawnattr_setsigmask(&attr, &empty);
  posix_spawnattr_setsigdefault(&attr, &defaults);
  posix_spawnattr_setflags(&attr, POSIX_SPAWN_SETSIGMASK | POSIX_SPAWN_SETSIGDEF);
  pid_t pid = -1;
  const int err = posix_spawn(&pid, argv[0], nullptr, &attr, argv.data(), environ);
  posix_spawnattr_destroy(&attr);
  if (err != 0) {
    std::fprintf(stderr, "alma launch: cannot start %s: %s\n", argv[0], std::strerror(err));
    return -1;
  }
  return pid;
}
}  // namespace

int RunLaunch(const LaunchFile& launch, const LaunchOptions& options) {
  BlockTerminationSignals();
  if (options.composed) return RunLaunchProcess(launch, "", options.duration_s);

  std::vector<Child> children;
  bool failed = false;
  for (const auto& p : launch.processes) {
    Child child;
    child.process = p.name;
    child.pid = Spawn({options.executable, "launch", launch.path, "--process", p.name});
    child.running = child.pid > 0;
    if (!child.running) failed = true;
    if (!options.quiet && child.running) {
      std::string names;
      for (const auto& c : p.components) names += (names.empty() ? "" : ", ") + c.name + " (" + c.type + ")";
      std::fprintf(stderr, "[launch] process %s pid %d: %s\n", p.name.c_str(), child.pid, names.c_str());
    }
    children.push_back(child);
  }

  using Clock = std::chrono::steady_clock;
  const auto start = Clock::now();
  bool stopping = failed;
  bool term_sent = false;
  Clock::time_point kill_at{};
  while (true) {
    const int sig = WaitForTerminationSignal(50);
    if (sig != 0 && !stopping) {
      if (!options.quiet) std::fprintf(stderr, "[launch] %s: stopping every process\n", strsignal(sig));
      stopping = true;
    }
    if (!stopping && options.duration_s > 0 &&
        std::chrono::duration<double>(Clock::now() - start).count() >= options.duration_s) {
      stopping = true;
    }
    size_t running = 0;
    for (auto& child : children) {
      if (!child.running) continue;
      int status = 0;
      const pid_t r = waitpid(child.pid, &status, WNOHANG);
      if (r == child.pid) {
        child.running = false;
        child.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
        if (child.exit_code != 0) failed = true;
        if (!options.quiet || child.exit_code != 0) {
          std::fprintf(stderr, "[launch] process %s (pid %d) exited with code %d\n", child.process.c_str(), child.pid,
                       child.exit_code);
        }
        if (!stopping && child.exit_code != 0) {
          std::fprintf(stderr, "[launch] process %s failed: stopping every process\n", child.process.c_str());
          stopping = true;
        }
      } else {
        ++running;
      }
    }
    if (running == 0) break;
    if (stopping && !term_sent) {
      for (auto& child : children) {
        if (child.running) kill(child.pid, SIGTERM);
      }
      term_sent = true;
      kill_at = Clock::now() + std::chrono::milliseconds(static_cast<int>(options.stop_timeout_s * 1000));
    }
    if (term_sent && Clock::now() > kill_at) {
      for (auto& child : children) {
        if (child.running) {
          std::fprintf(stderr, "[launch] process %s did not stop in %.0f s: killing it\n", child.process.c_str(),
                       options.stop_timeout_s);
          kill(child.pid, SIGKILL);
        }
      }
      kill_at = Clock::now() + std::chrono::hours(1);
      failed = true;
    }
  }
  // Segments a crashed or killed child left behind (a clean exit leaves none).
  const size_t removed = CleanZombieDdsShm();
  if (removed > 0 && !options.quiet) {
    std::fprintf(stderr, "[launch] removed %zu stale shared-memory files\n", removed);
  }
  return failed ? 1 : 0;
}

}  // namespace alma::runtime
