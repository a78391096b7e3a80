#pragma once
// Launch files (YAML): which components run, in which process, with which parameters. See docs/runtime.md.
//
//   transport: {domain_id: 0, shared_memory: true, interfaces: [], peers: []}   # all optional
//     security: {dir: DIR, identity: ID}   # optional DDS Security (docs/security.md); dir relative to this file
//   processes:
//     - name: control                # several components composed in one process
//       realtime: false            # or {priority: 80, cpu: 1, lock_memory: true, one_thread: true}
//       identity: wbc                # security identity of this process (default: security.identity, else name)
//       components:
//         - {name: talker, type: demo_talker, params: {rate_hz: 500}}
//         - {name: listener, type: demo_listener, params_file: listener.yaml}   # relative to this file
//         - {name: wbc, type: wbc, clock: sim}   # stepped by the simulation clock (lockstep, docs/sim.md)
//   components:                      # shorthand: each one in its own process named after it
//     - {name: other, type: demo_listener}
#include "alma/runtime/host.hpp"
#include "alma/runtime/participant.hpp"

#include <string>
#include <vector>

namespace alma::runtime {

struct LaunchProcess {
  std::string name;
  bool realtime = false;
  std::vector<ComponentSpec> components;
  std::string identity;  ///< DDS Security identity (empty: transport.security.identity, else the process name)
  RealtimeOptions rt;    ///< `realtime: {priority, cpu, lock_memory, one_thread}` (docs/deploy.md)
};

struct LaunchFile {
  std::string path;
  TransportConfig transport;
  std::vector<LaunchProcess> processes;
};

/// Parses and checks a launch file: structure, names (unique, ROS 2 rules), registered types, and every
/// component's parameters against its schema. Throws ParamError naming the file, key path and expectation.
LaunchFile LoadLaunchFile(const std::string& path, const ComponentRegistry& registry = ComponentRegistry::Global());

/// The security config of one process (identity: the process's `identity`, else transport.security.identity,
/// else the process name). Composed (process_name empty): transport.security as given.
SecurityConfig SecurityForProcess(const LaunchFile& launch, const std::string& process_name);

struct LaunchOptions {
  std::string executable;        ///< the `alma` binary spawned as `alma launch FILE --process NAME`
  double duration_s = 0.0;       ///< stop after this time (0: until SIGINT/SIGTERM)
  double stop_timeout_s = 10.0;  ///< SIGKILL after this long without exit
  bool composed = false;         ///< run every component in this one process instead
  bool quiet = false;
};

/// `alma launch`: spawns one child per process, monitors them, stops them all on SIGINT/SIGTERM (or after
/// duration_s), waits, then removes shared-memory segments the children left behind. Returns 0 when every
/// child exited cleanly. Must be called from main() before other threads exist.
int RunLaunch(const LaunchFile& launch, const LaunchOptions& options);
/// The child side: hosts the components of one process (or all of them) until SIGINT/SIGTERM.
/// process_name empty: all processes composed. Returns 0 on a clean run.
int RunLaunchProcess(const LaunchFile& launch, const std::string& process_name, double duration_s = 0.0);

}  // namespace alma::runtime
