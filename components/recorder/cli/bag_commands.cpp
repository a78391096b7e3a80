// `alma bag record | recover | info | play | export | plot` (docs/bag.md).
#include "alma/cli/registry.hpp"
#include "alma/recorder/bag_info.hpp"
#include "alma/recorder/dds.hpp"
#include "alma/recorder/flatten.hpp"
#include "alma/runtime/host.hpp"
#include "alma/runtime/messages.hpp"
#include "alma/runtime/topic_name.hpp"

#include <nlohmann/json.hpp>

#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <ctime>
#include <fstream>
#include <iostream>
#include <set>
#include <sstream>

namespace {

using alma::cli::ExitCode;
namespace rec = alma::recorder;
namespace mcap = alma::recorder::mcap;

[[noreturn]] void Fail(const std::string& command, const std::string& what, int code = 1) {
  std::cerr << "alma bag " << command << ": error: " << what << "\n";
  throw ExitCode(code);
}

std::string DefaultBagName() {
  std::time_t now = std::time(nullptr);
  char buf[64];
  std::strftime(buf, sizeof(buf), "alma_%Y%m%d_%H%M%S.mcap", std::localtime(&now));
  return buf;
}

std::string Seconds(uint64_t ns) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.3f s", 1e-9 * static_cast<double>(ns));
  return buf;
}

void AddRecord(CLI::App& bag) {
  auto* cmd = bag.add_subcommand("record", "Record DDS topics (or --all) into an MCAP file until Ctrl-C/SIGTERM");
  auto output = std::make_shared<std::string>();
  auto topics = std::make_shared<std::vector<std::string>>();
  auto all = std::make_shared<bool>(false);
  auto compression = std::make_shared<std::string>("zstd");
  auto chunk_kb = std::make_shared<int>(1024);
  auto flush_ms = std::make_shared<double>(100.0);
  auto duration = std::make_shared<double>(0.0);
  auto quiet = std::make_shared<bool>(false);
  cmd->add_option("-o,--output", *output, "Output file (default alma_YYYYmmdd_HHMMSS.mcap)");
  cmd->add_option("topics", *topics, "Topics to record (discovered while recording)");
  cmd->add_flag("-a,--all", *all, "Record every topic that any writer publishes");
  cmd->add_option("--compression", *compression, "Chunk compression: zstd, lz4 or none")->capture_default_str();
  cmd->add_option("--chunk-size", *chunk_kb, "Uncompressed chunk size, KiB")->capture_default_str()->check(CLI::Range(1, 1 << 20));
  cmd->add_option("--flush-interval", *flush_ms, "Maximum time between flushes to disk, ms (crash-safety bound)")
      ->capture_default_str()->check(CLI::Range(1.0, 60000.0));
  cmd->add_option("--duration", *duration, "Stop after this many seconds (0: until Ctrl-C/SIGTERM)")->check(CLI::Range(0.0, 1e9));
  cmd->add_flag("-q,--quiet", *quiet, "No summary at the end");
  cmd->callback([=] {
    if (*all == !topics->empty()) Fail("record", "name the topics to record or use --all (not both)", 2);
    rec::RecorderOptions options;
    options.path = output->empty() ? DefaultBagName() : *output;
    options.all = *all;
    for (const auto& t : *topics) {
      const std::string why = alma::runtime::TopicNameError(t);
      if (!why.empty()) Fail("record", "invalid topic name '" + t + "': " + why, 2);
      options.topics.push_back(t);
    }
    try {
      options.writer.compression = mcap::CompressionFromName(*compression);
    } catch (const std::exception& e) {
      Fail("record", e.what(), 2);
    }
    options.writer.chunk_size = static_cast<size_t>(*chunk_kb) * 1024;
    options.flush_interval_s = *flush_ms / 1000.0;
    alma::runtime::BlockTerminationSignals();  // before any thread starts: SIGINT/SIGTERM end the recording
    std::unique_ptr<rec::Recorder> recorder;
    try {
      recorder = std::make_unique<rec::Recorder>(options);
    } catch (const std::exception& e) {
      Fail("record", e.what());
    }
    if (!*quiet) std::cerr << "alma bag record: recording to " << options.path << " (Ctrl-C to stop)\n";
    const uint64_t start = alma::runtime::SteadyNowNs();
    bool warned = false;
    while (true) {
      if (alma::runtime::WaitForTerminationSignal(100) != 0) break;
      const double elapsed = 1e-9 * static_cast<double>(alma::runtime::SteadyNowNs() - start);
      if (*duration > 0 && elapsed >= *duration) break;
      if (!recorder->Error().empty()) break;
      if (!warned && elapsed > 3.0 && !*quiet) {
        for (const auto& t : recorder->MissingTopics()) {
          std::cerr << "alma bag record: warning: no writer of '" << t << "' discovered yet (still waiting)\n";
        }
        warned = true;
      }
    }
    const auto missing = recorder->MissingTopics();
    try {
      recorder->Stop();
    } catch (const std::exception& e) {
      Fail("record", e.what());
    }
    if (!*quiet) {
      std::cerr << "alma bag record: wrote " << recorder->Written() << " messages to " << options.path << "\n";
      for (const auto& s : recorder->Stats()) {
        std::cerr << "  " << s.topic << " (" << s.type << "): " << s.received;
        if (s.lost || s.rejected) std::cerr << "  (DDS reported " << s.lost << " lost, " << s.rejected << " rejected upstream)";
        std::cerr << "\n";
      }
    }
    if (!missing.empty()) {
      std::string list;
      for (const auto& t : missing) list += (list.empty() ? "'" : ", '") + t + "'";
      Fail("record", "no writer was ever discovered for " + list + " (unknown topic?); the file has the others", 3);
    }
  });
}

void AddRecover(CLI::App& bag) {
  auto* cmd = bag.add_subcommand("recover", "Rewrite a truncated or damaged MCAP file as a complete, indexed file");
  auto file = std::make_shared<std::string>();
  auto output = std::make_shared<std::string>();
  auto compression = std::make_shared<std::string>("zstd");
  cmd->add_option("file", *file, "The damaged file")->required();
  cmd->add_option("-o,--output", *output, "Output file (default: replace FILE, atomically)");
  cmd->add_option("--compression", *compression, "Chunk compression of the output: zstd, lz4 or none")->capture_default_str();
  cmd->callback([=] {
    mcap::WriterOptions options;
    try {
      options.compression = mcap::CompressionFromName(*compression);
    } catch (const std::exception& e) {
      Fail("recover", e.what(), 2);
    }
    mcap::RecoverResult r;
    try {
      r = mcap::Recover(*file, output->empty() ? *file : *output, options);
    } catch (const std::exception& e) {
      Fail("recover", e.what());
    }
    const std::string out = output->empty() ? *file : *output;
    if (r.input.complete && r.input.error.empty()) {
      std::cout << "'" << *file << "' was complete and valid; rewrote " << r.messages << " messages to '" << out << "'\n";
    } else {
      std::cout << "recovered " << r.messages << " messages into '" << out << "' (input: " << r.input.error
                << "; readable data ends at byte " << r.input.valid_end << ")\n";
    }
  });
}

void AddInfo(CLI::App& bag) {
  auto* cmd = bag.add_subcommand("info", "Topics, types, counts, duration and rates of an MCAP file (and its integrity)");
  auto file = std::make_shared<std::string>();
  auto json = std::make_shared<bool>(false);
  cmd->add_option("file", *file, "MCAP file")->required();
  cmd->add_flag("--json", *json, "Print one JSON object");
  cmd->callback([=] {
    rec::BagSummary s;
    try {
      s = rec::Summarize(*file);
    } catch (const std::exception& e) {
      Fail("info", e.what());
    }
    const auto& scan = s.scan;
    if (!scan.header_ok) Fail("info", "'" + *file + "': " + scan.error);
    const bool valid = scan.complete && scan.error.empty();
    const uint64_t duration = s.end_ns > s.start_ns ? s.end_ns - s.start_ns : 0;
    if (*json) {
      nlohmann::ordered_json j;
      j["file"] = *file;
      j["bytes"] = s.file_bytes;
      j["complete"] = scan.complete;
      j["valid"] = valid;
      j["error"] = scan.error;
      j["messages"] = scan.messages;
      j["chunks"] = scan.chunks;
      j["start_ns"] = s.start_ns;
      j["end_ns"] = s.end_ns;
      j["duration_s"] = 1e-9 * static_cast<double>(duration);
      j["topics"] = nlohmann::ordered_json::array();
      for (const auto& t : s.topics) {
        j["topics"].push_back({{"topic", t.topic}, {"type", t.type}, {"schema_encoding", t.schema_encoding},
                               {"message_encoding", t.message_encoding}, {"count", t.count}, {"rate_hz", t.RateHz()},
                               {"bytes", t.bytes}, {"sequence_gaps", t.sequence_gaps},
                               {"lost_upstream", t.upstream_lost}, {"qos", t.metadata}});
      }
      std::cout << j.dump() << std::endl;
    } else {
      std::printf("file:      %s (%llu bytes)\n", file->c_str(), static_cast<unsigned long long>(s.file_bytes));
      std::printf("library:   %s\n", scan.library.c_str());
      if (valid) {
        std::printf("status:    complete, indexed, CRCs valid\n");
      } else if (!scan.complete) {
        std::printf("status:    INCOMPLETE: %s\n           readable up to byte %llu; `alma bag recover %s` rebuilds the index\n",
                    scan.error.c_str(), static_cast<unsigned long long>(scan.valid_end), file->c_str());
      } else {
        std::printf("status:    DAMAGED: %s\n", scan.error.c_str());
      }
      std::printf("duration:  %s\n", Seconds(duration).c_str());
      std::printf("messages:  %llu in %llu chunks\n", static_cast<unsigned long long>(scan.messages),
                  static_cast<unsigned long long>(scan.chunks));
      std::printf("topics:\n");
      for (const auto& t : s.topics) {
        std::printf("  %-32s %-28s %9llu msgs  %9.2f Hz  (%s/%s)%s\n", t.topic.c_str(), t.type.c_str(),
                    static_cast<unsigned long long>(t.count), t.RateHz(), t.schema_encoding.c_str(),
                    t.message_encoding.c_str(),
                    (std::string(t.sequence_gaps ? " seq gaps: " + std::to_string(t.sequence_gaps) : "") +
                     (t.upstream_lost > 0 ? " (DDS reported " + std::to_string(t.upstream_lost) + " lost upstream)" : ""))
                        .c_str());
      }
    }
    if (!valid) throw ExitCode(2);
  });
}

void AddPlay(CLI::App& bag) {
  auto* cmd = bag.add_subcommand("play", "Republish an MCAP file with the original timing");
  auto options = std::make_shared<rec::PlayOptions>();
  cmd->add_option("file", options->path, "MCAP file")->required();
  cmd->add_option("-r,--rate", options->rate, "Time factor (2: twice as fast)")->capture_default_str();
  cmd->add_option("-t,--topics", options->topics, "Only these topics");
  cmd->add_flag("-l,--loop", options->loop, "Start over at the end");
  cmd->add_option("--wait-for-subscribers", options->wait_for_subscribers_s,
                  "Wait up to this many seconds for every topic to have a subscriber")->capture_default_str();
  cmd->callback([=] {
    alma::runtime::BlockTerminationSignals();
    std::atomic<bool> stop{false};
    std::atomic<bool> done{false};
    std::thread watcher([&] {
      while (!done.load()) {
        if (alma::runtime::WaitForTerminationSignal(100) != 0) stop.store(true);
      }
    });
    rec::PlayResult r;
    std::string error;
    try {
      r = rec::Play(*options, &stop);
    } catch (const std::exception& e) {
      error = e.what();
    }
    done.store(true);
    watcher.join();
    if (!error.empty()) Fail("play", error);
    std::cerr << "alma bag play: published " << r.published << " messages on " << r.writers << " topics"
              << (r.refused ? " (" + std::to_string(r.refused) + " refused)" : std::string()) << "\n";
  });
}

/// Rows of one topic: log time, publish time, sequence, then the flattened fields.
struct Table {
  std::vector<std::string> columns;
  std::vector<std::vector<std::string>> rows;
};

Table ExportTopic(const std::string& command, const std::string& path, const std::string& topic) {
  std::map<uint16_t, mcap::Schema> schemas;
  std::map<uint16_t, mcap::Channel> channels;
  std::set<uint16_t> selected;
  std::string type;
  Table table;
  std::map<std::string, size_t> column_index;
  std::string decode_error;
  auto column = [&](const std::string& name) {
    auto it = column_index.find(name);
    if (it != column_index.end()) return it->second;
    column_index[name] = table.columns.size();
    table.columns.push_back(name);
    return table.columns.size() - 1;
  };
  column("log_time_ns");
  column("publish_time_ns");
  column("sequence");
  std::unique_ptr<mcap::MappedFile> file;
  try {
    file = std::make_unique<mcap::MappedFile>(path);
  } catch (const std::exception& e) {
    Fail(command, e.what());
  }
  mcap::Visitor v;
  v.schema = [&](const mcap::Schema& s) { schemas[s.id] = s; };
  v.channel = [&](const mcap::Channel& c) {
    channels[c.id] = c;
    if (c.topic == topic) {
      selected.insert(c.id);
      type = schemas.count(c.schema_id) ? schemas[c.schema_id].name : "";
      if (auto m = c.metadata.find("type_name"); type.empty() && m != c.metadata.end()) type = m->second;
    }
  };
  v.message = [&](const mcap::Message& m) {
    if (!selected.count(m.channel_id) || !decode_error.empty()) return;
    std::string json, why;
    if (!rec::DecodeToJson(type, m.data, m.size, json, why)) {
      decode_error = "message " + std::to_string(table.rows.size()) + " of '" + topic + "': " + why;
      return;
    }
    std::vector<std::string> row(table.columns.size());
    row[0] = std::to_string(m.log_time);
    row[1] = std::to_string(m.publish_time);
    row[2] = std::to_string(m.sequence);
    for (const auto& [name, value] : rec::FlattenJson(json)) {
      const size_t i = column(name);
      if (row.size() <= i) row.resize(i + 1);
      row[i] = value;
    }
    table.rows.push_back(std::move(row));
  };
  const mcap::ScanResult scan = mcap::Scan(file->Data(), file->Size(), v);
  if (!scan.header_ok) Fail(command, "'" + path + "': " + scan.error);
  if (selected.empty()) {
    std::string list;
    for (const auto& [id, c] : channels) list += (list.empty() ? "" : ", ") + c.topic;
    Fail(command, "topic '" + topic + "' is not in '" + path + "' (topics: " + (list.empty() ? "none" : list) + ")");
  }
  if (!decode_error.empty()) Fail(command, decode_error);
  if (!scan.error.empty()) {
    std::cerr << "alma bag " << command << ": warning: '" << path << "': " << scan.error << " (exported what was readable)\n";
  }
  return table;
}

void WriteCsv(const Table& t, std::ostream& out) {
  for (size_t i = 0; i < t.columns.size(); ++i) out << (i ? "," : "") << rec::CsvField(t.columns[i]);
  out << "\n";
  for (const auto& row : t.rows) {
    for (size_t i = 0; i < t.columns.size(); ++i) out << (i ? "," : "") << (i < row.size() ? rec::CsvField(row[i]) : "");
    out << "\n";
  }
}

void AddExport(CLI::App& bag) {
  auto* cmd = bag.add_subcommand("export", "Export one topic's messages (fields as columns)");
  auto file = std::make_shared<std::string>();
  auto topic = std::make_shared<std::string>();
  auto csv = std::make_shared<bool>(false);
  auto output = std::make_shared<std::string>();
  cmd->add_option("file", *file, "MCAP file")->required();
  cmd->add_option("--topic", *topic, "Topic to export")->required();
  cmd->add_flag("--csv", *csv, "CSV output (the only format)")->required();
  cmd->add_option("-o,--output", *output, "Output file (default: standard output)");
  cmd->callback([=] {
    const Table t = ExportTopic("export", *file, *topic);
    if (output->empty()) {
      WriteCsv(t, std::cout);
      return;
    }
    std::ofstream out(*output);
    if (!out) Fail("export", "cannot create '" + *output + "'");
    WriteCsv(t, out);
    if (!out.flush()) Fail("export", "cannot write '" + *output + "'");
  });
}

const char* kPlotScript = R"PY(
import csv, sys
import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt
out, title, n = sys.argv[1], sys.argv[2], int(sys.argv[3])
series = sys.argv[4:4 + 2 * n]
fig, axes = plt.subplots(n, 1, sharex=True, figsize=(8, 2.2 * n + 0.8), squeeze=False)
for k in range(n):
    path, label = series[2 * k], series[2 * k + 1]
    t, y = [], []
    with open(path) as f:
        for row in csv.reader(f):
            t.append(float(row[0])); y.append(float(row[1]))
    ax = axes[k][0]
    ax.plot(t, y, linewidth=1.0)
    ax.set_ylabel(label, fontsize=8)
    ax.grid(True, alpha=0.3)
axes[-1][0].set_xlabel("time [s]")
if title:
    fig.suptitle(title)
fig.tight_layout()
fig.savefig(out, dpi=120)
)PY";

void AddPlot(CLI::App& bag) {
  auto* cmd = bag.add_subcommand(
      "plot", "PNG plot of fields over time, e.g. alma bag plot run.mcap /alma/object_state:objects[0].q[0] -o door.png");
  auto file = std::make_shared<std::string>();
  auto fields = std::make_shared<std::vector<std::string>>();
  auto output = std::make_shared<std::string>("plot.png");
  auto title = std::make_shared<std::string>();
  auto stamp = std::make_shared<bool>(false);
  cmd->add_option("file", *file, "MCAP file")->required();
  cmd->add_option("fields", *fields, "TOPIC:FIELD, one subplot each (field names as in `alma bag export`)")->required();
  cmd->add_option("-o,--output", *output, "PNG file")->capture_default_str();
  cmd->add_option("--title", *title, "Figure title");
  cmd->add_flag("--stamp", *stamp, "Time axis from header.stamp_ns (default: receive time)");
  cmd->callback([=] {
    std::map<std::string, Table> tables;
    std::vector<std::string> csvs;
    char dir_template[] = "/tmp/alma_bag_plot_XXXXXX";
    if (mkdtemp(dir_template) == nullptr) Fail("plot", "cannot create a temporary directory");
    const std::string dir = dir_template;
    auto cleanup = [&] {
      for (const auto& c : csvs) std::remove(c.c_str());
      rmdir(dir.c_str());
    };
    std::vector<std::string> args = {"python3", "-c", kPlotScript, *output, *title, std::to_string(fields->size())};
    for (const auto& f : *fields) {
      const size_t colon = f.find(':');
      if (colon == std::string::npos || colon == 0 || colon + 1 == f.size()) {
        cleanup();
        Fail("plot", "field '" + f + "': expected TOPIC:FIELD, e.g. /alma/robot_state:contact_force[14]", 2);
      }
      const std::string topic = f.substr(0, colon), field = f.substr(colon + 1);
      if (!tables.count(topic)) tables[topic] = ExportTopic("plot", *file, topic);
      const Table& t = tables[topic];
      size_t col = t.columns.size(), time_col = 0;
      for (size_t i = 0; i < t.columns.size(); ++i) {
        if (t.columns[i] == field) col = i;
        if (*stamp && t.columns[i] == "header.stamp_ns") time_col = i;
      }
      if (col == t.columns.size()) {
        std::string some;
        for (size_t i = 3; i < t.columns.size() && i < 12; ++i) some += (some.empty() ? "" : ", ") + t.columns[i];
        cleanup();
        Fail("plot", "topic '" + topic + "' has no field '" + field + "' (fields: " + some + ", ...)");
      }
      const std::string path = dir + "/series" + std::to_string(csvs.size()) + ".csv";
      csvs.push_back(path);
      std::ofstream out(path);
      double t0 = -1;
      for (const auto& row : t.rows) {
        if (col >= row.size() || row[col].empty()) continue;
        const double time = 1e-9 * std::stod(row[time_col]);
        if (t0 < 0) t0 = time;
        out << (time - t0) << "," << row[col] << "\n";
      }
      args.push_back(path);
      args.push_back(f);
    }
    // matplotlib (Debian's python3-matplotlib); the system interpreter first.
    const char* python = access("/usr/bin/python3", X_OK) == 0 ? "/usr/bin/python3" : "python3";
    pid_t pid = fork();
    if (pid == 0) {
      std::vector<char*> argv;
      for (auto& a : args) argv.push_back(a.data());
      argv.push_back(nullptr);
      execvp(python, argv.data());
      _exit(127);
    }
    int status = 0;
    waitpid(pid, &status, 0);
    cleanup();
    if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
      Fail("plot", std::string("python3 with matplotlib failed (install python3-matplotlib); exit ") +
                       std::to_string(WIFEXITED(status) ? WEXITSTATUS(status) : -1));
    }
    std::cout << "wrote " << *output << "\n";
  });
}

void AddBagCommands(CLI::App& app) {
  auto* bag = app.add_subcommand("bag", "Record, inspect, recover, replay, export and plot MCAP files");
  bag->require_subcommand(1);
  AddRecord(*bag);
  AddRecover(*bag);
  AddInfo(*bag);
  AddPlay(*bag);
  AddExport(*bag);
  AddPlot(*bag);
}

}  // namespace

ALMA_CLI_COMMAND("", AddBagCommands);
