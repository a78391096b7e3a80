// The MCAP writer and reader without DDS: round trips with every compression, indexes and CRCs, cuts at every
// position (crash safety), corruption, recovery, the embedded IDL and the CSV flattening.
#include "alma/recorder/bag_info.hpp"
#include "alma/recorder/flatten.hpp"
#include "alma/recorder/idl_schemas.hpp"
#include "alma/recorder/mcap.hpp"

#include <gtest/gtest.h>

#include <unistd.h>

#include <cstdlib>
#include <fstream>
#include <random>

namespace alma::recorder::mcap {
namespace {

std::string TempPath(const std::string& name) {
  return ::testing::TempDir() + "/mcap_test_" + std::to_string(getpid()) + "_" + name;
}

std::vector<uint8_t> ReadAll(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::vector<uint8_t>((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

void WriteAll(const std::string& path, const uint8_t* data, size_t size) {
  std::ofstream out(path, std::ios::binary);
  out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
}

struct Msg {
  uint16_t channel;
  uint32_t seq;
  uint64_t log, pub;
  std::vector<uint8_t> data;
};

/// Writes `count` messages on two channels, flushing every `flush_every` messages; returns what it wrote.
std::vector<Msg> WriteSample(const std::string& path, Compression c, int count, int flush_every,
                             std::vector<uint64_t>* flushed_at = nullptr) {
  Writer w;
  WriterOptions o;
  o.compression = c;
  o.chunk_size = 4096;
  o.sync = false;
  w.Open(path, o);
  const uint16_t s = w.AddSchema("alma::msg::Test", "omgidl", "struct Test { long x; };");
  const uint16_t a = w.AddChannel(s, "/a", "cdr", {{"reliability", "reliable"}});
  const uint16_t b = w.AddChannel(s, "/b", "cdr", {});
  std::mt19937 rng(7);
  std::vector<Msg> out;
  for (int i = 0; i < count; ++i) {
    Msg m{i % 3 == 0 ? b : a, static_cast<uint32_t>(i), 1000u + 10u * static_cast<uint64_t>(i),
          500u + static_cast<uint64_t>(i), std::vector<uint8_t>(8 + rng() % 300)};
    for (auto& x : m.data) x = static_cast<uint8_t>(rng() % 7);  // compressible
    w.Write({m.channel, m.seq, m.log, m.pub, m.data.data(), m.data.size()});
    out.push_back(std::move(m));
    if (flush_every > 0 && (i + 1) % flush_every == 0) {
      w.Flush();
      if (flushed_at) flushed_at->push_back(w.BytesWritten());
    }
  }
  w.AddMetadata({"alma_recorder", {{"lost_upstream:/a", "0"}, {"received:/a", "7"}}});
  w.Close();
  return out;
}

std::vector<Msg> ReadBack(const uint8_t* data, size_t size, ScanResult* result = nullptr) {
  std::vector<Msg> out;
  Visitor v;
  v.message = [&](const Message& m) {
    out.push_back({m.channel_id, m.sequence, m.log_time, m.publish_time, std::vector<uint8_t>(m.data, m.data + m.size)});
  };
  ScanResult r = Scan(data, size, v);
  if (result) *result = r;
  return out;
}

void ExpectSame(const std::vector<Msg>& a, const std::vector<Msg>& b, size_t n) {
  ASSERT_GE(a.size(), n);
  ASSERT_GE(b.size(), n);
  for (size_t i = 0; i < n; ++i) {
    EXPECT_EQ(a[i].channel, b[i].channel) << i;
    EXPECT_EQ(a[i].seq, b[i].seq) << i;
    EXPECT_EQ(a[i].log, b[i].log) << i;
    EXPECT_EQ(a[i].pub, b[i].pub) << i;
    EXPECT_EQ(a[i].data, b[i].data) << i;
  }
}

TEST(Crc32, KnownVectors) {
  EXPECT_EQ(Crc32("123456789", 9), 0xCBF43926u);
  EXPECT_EQ(Crc32("", 0), 0u);
  std::string s(1000, 'x');
  uint32_t c = Crc32Init();
  c = Crc32Update(c, s.data(), 3);
  c = Crc32Update(c, s.data() + 3, s.size() - 3);
  EXPECT_EQ(Crc32Final(c), Crc32(s.data(), s.size()));
}

TEST(Mcap, RoundTripEveryCompression) {
  for (Compression c : {Compression::kNone, Compression::kZstd, Compression::kLz4}) {
    const std::string path = TempPath(std::string("rt_") + CompressionName(c) + ".mcap");
    const auto written = WriteSample(path, c, 500, 0);
    const auto bytes = ReadAll(path);
    ScanResult r;
    const auto read = ReadBack(bytes.data(), bytes.size(), &r);
    EXPECT_TRUE(r.complete) << r.error;
    EXPECT_TRUE(r.data_crc_ok);
    EXPECT_TRUE(r.summary_crc_ok);
    EXPECT_TRUE(r.indexes_ok);
    EXPECT_EQ(r.error, "");
    EXPECT_GT(r.chunks, 5u);  // 4 KiB chunks
    ASSERT_EQ(read.size(), written.size());
    ExpectSame(read, written, written.size());
    EXPECT_EQ(r.summary_statistics.message_count, 500u);
    EXPECT_EQ(r.summary_statistics.metadata_count, 1u);
    std::vector<Metadata> md;
    Visitor v;
    v.metadata = [&](const Metadata& m) { md.push_back(m); };
    Scan(bytes.data(), bytes.size(), v);
    ASSERT_EQ(md.size(), 1u);
    EXPECT_EQ(md[0].name, "alma_recorder");
    EXPECT_EQ(md[0].metadata.at("received:/a"), "7");
    BagSummary s = Summarize(path);
    ASSERT_EQ(s.topics.size(), 2u);
    EXPECT_EQ(s.topics[0].topic, "/a");
    EXPECT_EQ(s.topics[0].type, "alma::msg::Test");
    EXPECT_EQ(s.topics[0].metadata.at("reliability"), "reliable");
    EXPECT_EQ(s.topics[0].count + s.topics[1].count, 500u);
    std::remove(path.c_str());
  }
}

TEST(Mcap, EveryCutKeepsEverythingBeforeTheLastFlush) {
  const std::string path = TempPath("cut.mcap");
  std::vector<uint64_t> flushed_at;
  const auto written = WriteSample(path, Compression::kZstd, 120, 10, &flushed_at);
  const auto bytes = ReadAll(path);
  ASSERT_EQ(flushed_at.size(), 12u);
  for (size_t cut = 0; cut < bytes.size(); cut += 7) {
    ScanResult r;
    const auto read = ReadBack(bytes.data(), cut, &r);
    EXPECT_FALSE(r.complete) << cut;
    EXPECT_FALSE(r.error.empty()) << cut;
    size_t flushed_messages = 0;
    for (size_t i = 0; i < flushed_at.size(); ++i) {
      if (flushed_at[i] <= cut) flushed_messages = 10 * (i + 1);
    }
    ASSERT_GE(read.size(), flushed_messages) << "cut at " << cut;
    ExpectSame(read, written, read.size());
  }
  std::remove(path.c_str());
}

TEST(Mcap, RecoverRebuildsACompleteIndexedFile) {
  const std::string path = TempPath("recover_in.mcap"), out = TempPath("recover_out.mcap");
  std::vector<uint64_t> flushed_at;
  const auto written = WriteSample(path, Compression::kLz4, 100, 10, &flushed_at);
  auto bytes = ReadAll(path);
  const size_t cut = static_cast<size_t>(flushed_at[6]) + 5;  // inside the 8th chunk
  WriteAll(path, bytes.data(), cut);
  const RecoverResult r = Recover(path, out, WriterOptions{});
  EXPECT_FALSE(r.input.complete);
  EXPECT_EQ(r.messages, 70u);
  const auto fixed = ReadAll(out);
  ScanResult s;
  const auto read = ReadBack(fixed.data(), fixed.size(), &s);
  EXPECT_TRUE(s.complete && s.indexes_ok && s.data_crc_ok && s.summary_crc_ok) << s.error;
  ASSERT_EQ(read.size(), 70u);
  ExpectSame(read, written, 70);
  // In place, on the recovered file: a no-op that keeps everything.
  const RecoverResult again = Recover(out, out, WriterOptions{});
  EXPECT_TRUE(again.input.complete);
  EXPECT_EQ(again.messages, 70u);
  std::remove(path.c_str());
  std::remove(out.c_str());
}

TEST(Mcap, CorruptionIsReportedNeverCrashes) {
  const std::string path = TempPath("corrupt.mcap");
  WriteSample(path, Compression::kNone, 200, 0);
  const auto good = ReadAll(path);
  // A flipped byte in the middle of the data: the chunk CRC (or structure) catches it.
  auto bad = good;
  bad[bad.size() / 3] ^= 0x40;
  ScanResult r;
  ReadBack(bad.data(), bad.size(), &r);
  EXPECT_FALSE(r.error.empty());
  // Random damage anywhere: always a clean report.
  std::mt19937 rng(3);
  for (int trial = 0; trial < 300; ++trial) {
    auto b = good;
    for (int k = 0; k < 1 + trial % 4; ++k) b[rng() % b.size()] = static_cast<uint8_t>(rng());
    ScanResult rr;
    ReadBack(b.data(), b.size() - (trial % 5 == 0 ? rng() % 64 : 0), &rr);
    if (rr.error.empty()) {
      EXPECT_TRUE(rr.complete);
    }
  }
  // Not MCAP at all.
  const std::string text = "hello, this is not a bag";
  const ScanResult t = Scan(reinterpret_cast<const uint8_t*>(text.data()), text.size(), {});
  EXPECT_FALSE(t.header_ok);
  EXPECT_NE(t.error.find("not an MCAP file"), std::string::npos);
  std::remove(path.c_str());
}

TEST(Mcap, UnwritableAndMissingPathsNameThePath) {
  Writer w;
  try {
    w.Open("/nonexistent_dir_alma/x.mcap", WriterOptions{});
    FAIL() << "Open succeeded";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent_dir_alma/x.mcap"), std::string::npos) << e.what();
  }
  try {
    MappedFile f("/nonexistent_dir_alma/y.mcap");
    FAIL() << "open succeeded";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent_dir_alma/y.mcap"), std::string::npos) << e.what();
  }
  EXPECT_THROW(CompressionFromName("gzip"), std::invalid_argument);
  EXPECT_THROW(Recover("/nonexistent_dir_alma/y.mcap", TempPath("never.mcap"), {}), std::runtime_error);
}

TEST(IdlSchemas, FlattenedTextIsSelfContained) {
  const std::string js = FlattenedIdl("alma::msg::JointState");
  EXPECT_NE(js.find("struct MessageHeader"), std::string::npos);
  EXPECT_NE(js.find("struct JointState"), std::string::npos);
  EXPECT_EQ(js.find("#include"), std::string::npos);
  EXPECT_LT(js.find("struct MessageHeader"), js.find("struct JointState"));
  // TaskReference includes GaitCommand.idl, which includes Common.idl: each file once.
  const std::string tr = FlattenedIdl("TaskReference");
  EXPECT_EQ(tr.find("struct MessageHeader"), tr.rfind("struct MessageHeader"));
  EXPECT_NE(tr.find("struct GaitSpec"), std::string::npos);
  EXPECT_EQ(FlattenedIdl("alma::msg::NoSuchType"), "");
  EXPECT_NE(FlattenedIdl("GaitSpec"), "");  // defined in GaitCommand.idl
  const std::vector<IdlFile> cyc = {{"a.idl", "#include \"b.idl\"\n"}, {"b.idl", "#include \"a.idl\"\n"}};
  EXPECT_THROW(FlattenIdl("a.idl", cyc), std::runtime_error);
  const std::vector<IdlFile> missing = {{"a.idl", "#include \"zz.idl\"\n"}};
  EXPECT_THROW(FlattenIdl("a.idl", missing), std::runtime_error);
}

TEST(Flatten, JsonToColumns) {
  const auto cols = FlattenJson(R"({"header": {"seq": 3, "frame_id": "base"}, "q": [0.5, 1], "ok": true})");
  ASSERT_EQ(cols.size(), 5u);
  EXPECT_EQ(cols[0].first, "header.seq");
  EXPECT_EQ(cols[0].second, "3");
  EXPECT_EQ(cols[1].second, "base");
  EXPECT_EQ(cols[2].first, "q[0]");
  EXPECT_EQ(cols[3].first, "q[1]");
  EXPECT_EQ(cols[4].second, "1");
  EXPECT_THROW(FlattenJson("{"), std::invalid_argument);
  EXPECT_EQ(CsvField("a,b"), "\"a,b\"");
  EXPECT_EQ(CsvField("x"), "x");
}

// Writes the fuzz corpus (valid files of every compression) when ALMA_WRITE_FUZZ_CORPUS names a directory.
TEST(Mcap, WriteFuzzCorpus) {
  const char* dir = std::getenv("ALMA_WRITE_FUZZ_CORPUS");
  if (dir == nullptr) GTEST_SKIP() << "ALMA_WRITE_FUZZ_CORPUS not set";
  for (Compression c : {Compression::kNone, Compression::kZstd, Compression::kLz4}) {
    WriteSample(std::string(dir) + "/valid_" + (c == Compression::kNone ? "none" : CompressionName(c)) + ".mcap", c,
                12, 5);
  }
}

}  // namespace
}  // namespace alma::recorder::mcap
