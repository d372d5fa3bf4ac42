// `panoptes emulate`: a dataset sequence served as live devices on their real protocols
// (hw/emulators/rig_emulator.h), with the devices.yaml `record` reads. The cameras need
// 127.0.0.2.. on an interface: where they are not, the command re-runs itself in a private
// network namespace (a user namespace maps root) whose lo holds them; COMMAND runs there too.
#include <arpa/inet.h>
#include <ifaddrs.h>
#include <netinet/in.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <memory>
#include <set>
#include <thread>

#include "core/io/dataset.h"
#include "hw/emulators/rig_emulator.h"
#include "validation/cli/commands.h"

namespace panoptes::cli {
namespace {

struct EmulateOptions {
  std::string dataset, sequence, devices_out;
  double loss = 0, speed = 1;
  bool in_namespace = false;
  std::vector<std::string> command;
};

volatile std::sig_atomic_t g_signal = 0;
void OnSignal(int sig) { g_signal = sig; }

int64_t RealtimeNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch()).count();
}

std::string PickSequence(const io::DatasetReader& reader, const std::string& wanted) {
  const auto& seqs = reader.description().sequences;
  std::string names;
  for (const auto& s : seqs) names += (names.empty() ? "" : ", ") + s.name;
  if (!wanted.empty()) {
    PANOPTES_INPUT_CHECK(reader.description().Find(wanted), "--sequence", "no sequence '" << wanted << "' in " << reader.dir() << " (" << names << ")");
    return wanted;
  }
  PANOPTES_INPUT_CHECK(seqs.size() == 1, reader.dir(), seqs.size() << " sequences: pick one with --sequence (" << names << ")");
  return seqs[0].name;
}

// Whether every address is held by an interface (as Aravis's fake camera needs).
bool AllHeld(const std::vector<std::string>& addresses) {
  std::set<std::string> held;
  ifaddrs* list = nullptr;
  if (::getifaddrs(&list) != 0) return false;
  for (ifaddrs* a = list; a; a = a->ifa_next)
    if (a->ifa_addr && a->ifa_addr->sa_family == AF_INET) {
      char buf[INET_ADDRSTRLEN];
      ::inet_ntop(AF_INET, &reinterpret_cast<sockaddr_in*>(a->ifa_addr)->sin_addr, buf, sizeof buf);
      held.insert(buf);
    }
  ::freeifaddrs(list);
  for (const auto& a : addresses)
    if (!held.count(a)) return false;
  return true;
}

std::string ShellQuote(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

// This process's own command line, `--in-namespace` added after `emulate`.
std::vector<std::string> SelfArgs() {
  std::ifstream f("/proc/self/cmdline", std::ios::binary);
  std::vector<std::string> args;
  for (std::string a; std::getline(f, a, '\0');) args.push_back(a);
  PANOPTES_INPUT_CHECK(!args.empty(), "/proc/self/cmdline", "cannot read this process's command line");
  char exe[4096];
  const ssize_t n = ::readlink("/proc/self/exe", exe, sizeof exe - 1);
  if (n > 0) args[0] = std::string(exe, size_t(n));
  for (size_t i = 1; i < args.size(); ++i)
    if (args[i] == "emulate") {
      args.insert(args.begin() + long(i) + 1, "--in-namespace");
      break;
    }
  return args;
}

// Re-runs this command in a new user + network namespace whose lo holds the cameras' addresses
// (never touching the machine's own interfaces); returns only by throwing.
[[noreturn]] void ReexecInNamespace(const std::vector<std::string>& addresses) {
  std::string setup = "ip link set lo up";
  for (const auto& a : addresses) setup += " && ip addr add " + a + "/8 dev lo";
  // A dry run first, so that a refusal is one clear line rather than unshare's exit status.
  FILE* probe = ::popen(("unshare --map-root-user --net sh -c " + ShellQuote(setup) + " 2>&1").c_str(), "r");
  std::string why;
  char line[256];
  while (probe && std::fgets(line, sizeof line, probe))
    if (why.empty()) why = line;
  const int status = probe ? ::pclose(probe) : -1;
  if (!why.empty() && why.back() == '\n') why.pop_back();
  PANOPTES_INPUT_CHECK(status == 0, "emulate",
                       "cannot make a network namespace for the cameras' addresses (unshare --map-root-user --net: "
                           << (why.empty() ? "failed" : why) << "); add " << addresses.front() << ".. to lo, or allow user namespaces");
  std::string script = setup + " && exec";
  for (const auto& a : SelfArgs()) script += " " + ShellQuote(a);
  std::fflush(nullptr);
  ::execlp("unshare", "unshare", "--map-root-user", "--net", "sh", "-c", script.c_str(), static_cast<char*>(nullptr));
  throw InputError("emulate", std::string("cannot run unshare: ") + std::strerror(errno));
}

// COMMAND in this namespace, to its end; SIGINT / SIGTERM passed on. Its exit code (128 + N
// for a signal N).
int RunCommand(const std::vector<std::string>& command) {
  std::fflush(nullptr);
  const pid_t pid = ::fork();
  PANOPTES_INPUT_CHECK(pid >= 0, "emulate", "cannot fork: " << std::strerror(errno));
  if (pid == 0) {
    std::vector<char*> argv;
    for (const auto& a : command) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    ::execvp(argv[0], argv.data());
    std::fprintf(stderr, "panoptes: error: %s: cannot run: %s\n", argv[0], std::strerror(errno));
    ::_exit(127);
  }
  int status = 0;
  bool passed_on = false;
  for (;;) {
    const pid_t r = ::waitpid(pid, &status, WNOHANG);
    if (r == pid) break;
    PANOPTES_INPUT_CHECK(r == 0 || errno == EINTR, "emulate", "waitpid: " << std::strerror(errno));
    if (g_signal && !passed_on) ::kill(pid, SIGTERM), passed_on = true;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

void Emulate(const EmulateOptions& o) {
  const io::DatasetReader reader(o.dataset);
  const std::string sequence = PickSequence(reader, o.sequence);
  hw::RigEmulatorOptions eo;
  eo.speed = o.speed, eo.gvsp_lost_packet_ratio = o.loss;
  const auto addresses = hw::RigEmulator::CameraAddresses(reader, sequence, eo);
  if (!addresses.empty() && !AllHeld(addresses)) {
    PANOPTES_INPUT_CHECK(!o.in_namespace, "emulate", addresses.front() << ".. are not on lo inside the namespace");
    ReexecInNamespace(addresses);
  }
  std::signal(SIGINT, OnSignal), std::signal(SIGTERM, OnSignal);
  auto emu = std::make_unique<hw::RigEmulator>(reader, sequence, eo);
  hw::WriteDevicesYaml(o.devices_out, emu->devices());  // temp + rename
  for (const auto& line : emu->served()) std::printf("%s\n", line.c_str());
  std::printf("%s: %s, time map realtime = source + %lld ns, %.3f s to its end\n", o.devices_out.c_str(), sequence.c_str(),
              static_cast<long long>(emu->offset_ns()), double(emu->end_realtime_ns() - RealtimeNs()) * 1e-9);
  int code = 0;
  if (!o.command.empty()) {
    // For COMMAND: the time map, and the seconds until the sequence's end (a recorder's duration).
    ::setenv("PANOPTES_EMULATE_OFFSET_NS", std::to_string(emu->offset_ns()).c_str(), 1);
    char left[32];
    std::snprintf(left, sizeof left, "%.3f", double(emu->end_realtime_ns() - RealtimeNs()) * 1e-9 + 0.5);
    ::setenv("PANOPTES_EMULATE_SECONDS_LEFT", left, 1);
    code = RunCommand(o.command);
  } else {
    const int64_t until = emu->end_realtime_ns() + 500'000'000;
    while (!g_signal && RealtimeNs() < until) std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  emu->Stop();
  for (const auto& [camera, n] : emu->SkippedFrames())
    if (n > 0) std::printf("%s: %lld source frames never shown (the fake camera's timer woke a period late)\n", camera.c_str(), static_cast<long long>(n));
  emu.reset();  // every emulator stopped before the exit
  std::fflush(nullptr);
  if (code != 0) std::exit(code);
}

}  // namespace

void RegisterEmulate(CLI::App& app) {
  auto* cmd = app.add_subcommand("emulate", "Serve a dataset sequence as live devices on their real protocols (GigE Vision fake cameras "
                                            "on 127.0.0.2.., the lidar's capture.pcap over UDP, the rangefinder on a pty, the IMU as "
                                            "`bus: emulated`), write the devices.yaml `record` opens them by, then run COMMAND in the "
                                            "same network namespace and exit with its code; without COMMAND, serve to the sequence's "
                                            "end (+0.5 s) or SIGINT/SIGTERM. Re-runs itself under `unshare --map-root-user --net` "
                                            "where lo does not hold the cameras' addresses. COMMAND gets PANOPTES_EMULATE_OFFSET_NS "
                                            "(realtime = source time + it) and PANOPTES_EMULATE_SECONDS_LEFT (to the sequence's end "
                                            "+ 0.5 s) in its environment.");
  auto o = std::make_shared<EmulateOptions>();
  cmd->add_option("--dataset", o->dataset, "dataset directory (docs/formats.md)")->required();
  cmd->add_option("--sequence", o->sequence, "sequence to serve (default: the only one)");
  cmd->add_option("--devices-out", o->devices_out, "devices.yaml to write (atomically)")->required();
  cmd->add_option("--loss", o->loss, "GVSP packet loss ratio of every camera, 0..1 (default 0)")->check(CLI::Range(0.0, 1.0));
  cmd->add_option("--speed", o->speed, "playback speed, x the recorded pace (default 1; an IMU needs 1)")->check(Positive());
  cmd->add_flag("--in-namespace", o->in_namespace, "set by the re-run inside the namespace")->group("");
  cmd->add_option("COMMAND", o->command, "after --: the command to run while serving (e.g. panoptes record ...)");
  cmd->callback([o] { Emulate(*o); });
}

}  // namespace panoptes::cli
