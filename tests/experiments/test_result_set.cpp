// Crash-consistent output folders: a result set is published whole or not at all, an
// interrupted publish is completed or discarded by the next command, a held folder is refused,
// and a record's checksums find a missing or changed file.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>

#include "mssfem/experiments/results/result_set.hpp"
#include "mssfem/experiments/results/results.hpp"
#include "mssfem/mesh/error.hpp"

namespace fs = std::filesystem;
using namespace mssfem;
using namespace mssfem::experiments;

namespace {

fs::path fresh_dir(const std::string& name) {
  const fs::path d =
      fs::temp_directory_path() / ("mssfem_result_set_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  return d;
}

void put(const fs::path& p, const std::string& text) {
  fs::create_directories(p.parent_path());
  std::ofstream(p) << text;
}

std::string get(const fs::path& p) {
  std::ifstream f(p);
  return std::string(std::istreambuf_iterator<char>(f), {});
}

/// A study "s" whose set is s.json plus the given files (name -> content).
void publish(const fs::path& out, const std::map<std::string, std::string>& files) {
  ResultSet set(out.string(), "s");
  for (const auto& [name, text] : files) put(fs::path(set.staging()) / name, text);
  write_json((fs::path(set.staging()) / "s.json").string(), {{"study", "s"}});
  set.publish();
}

}  // namespace

TEST(ResultSet, PublishesTheWholeSetAndItsChecksums) {
  const fs::path out = fresh_dir("publish");
  const OutputLock lock(out.string());
  publish(out, {{"s.csv", "a,b\n1,2\n"}, {"nodes/s_1.csv", "x\n1\n"}});
  EXPECT_EQ(get(out / "s.csv"), "a,b\n1,2\n");
  EXPECT_EQ(get(out / "nodes/s_1.csv"), "x\n1\n");
  EXPECT_FALSE(fs::exists(out / ".staging-s"));
  std::ifstream f(out / "s.json");
  const nlohmann::json j = nlohmann::json::parse(f);
  ASSERT_EQ(j["files"].size(), 2u);
  EXPECT_EQ(j["files"][0]["path"], "nodes/s_1.csv");
  EXPECT_EQ(j["files"][1]["bytes"], 8);
  EXPECT_EQ(j["files"][1]["crc32"], "0a97077b");  // zlib.crc32(b"a,b\n1,2\n")
  std::string why;
  EXPECT_TRUE(result_set_intact((out / "s.json").string(), &why)) << why;

  put(out / "s.csv", "a,b\n1,3\n");  // same size, other bytes
  EXPECT_FALSE(result_set_intact((out / "s.json").string(), &why));
  EXPECT_NE(why.find("CRC-32"), std::string::npos) << why;
  fs::remove(out / "nodes/s_1.csv");
  EXPECT_FALSE(result_set_intact((out / "s.json").string(), &why));
  EXPECT_NE(why.find("missing"), std::string::npos) << why;
  fs::remove_all(out);
}

TEST(ResultSet, ANewSetRemovesTheFilesOnlyTheOldOneListed) {
  const fs::path out = fresh_dir("replace");
  const OutputLock lock(out.string());
  publish(out, {{"s.csv", "old\n"}, {"s_modelA.csv", "A\n"}});
  publish(out, {{"s.csv", "new\n"}, {"s_modelB.csv", "B\n"}});
  EXPECT_EQ(get(out / "s.csv"), "new\n");
  EXPECT_FALSE(fs::exists(out / "s_modelA.csv"));
  EXPECT_TRUE(fs::exists(out / "s_modelB.csv"));
  EXPECT_TRUE(result_set_intact((out / "s.json").string()));
  fs::remove_all(out);
}

TEST(ResultSet, AFailedStudyLeavesTheOldSetUntouched) {
  const fs::path out = fresh_dir("failed");
  const OutputLock lock(out.string());
  publish(out, {{"s.csv", "old\n"}});
  try {
    ResultSet set(out.string(), "s");
    put(fs::path(set.staging()) / "s.csv", "half\n");
    throw std::runtime_error("the study failed");
  } catch (const std::runtime_error&) {
  }
  EXPECT_EQ(get(out / "s.csv"), "old\n");
  EXPECT_FALSE(fs::exists(out / ".staging-s"));
  EXPECT_TRUE(result_set_intact((out / "s.json").string()));
  fs::remove_all(out);
}

TEST(ResultSet, TheNextCommandCompletesACommittedPublishAndDiscardsAnUncommittedOne) {
  const fs::path out = fresh_dir("recover");
  {
    const OutputLock lock(out.string());
    publish(out, {{"s.csv", "old\n"}, {"s_1.csv", "old 1\n"}});
  }
  // A run killed after its commit point: the manifest is written and s.csv already moved;
  // s_1.csv and the record are still staged.
  const fs::path st = out / ".staging-s";
  put(st / "s_1.csv", "new 1\n");
  put(out / "s.csv", "new\n");
  write_json((st / "s.json").string(),
             {{"files",
               {{{"path", "s.csv"}, {"bytes", 4}, {"crc32", "340a50c8"}},
                {{"path", "s_1.csv"}, {"bytes", 6}, {"crc32", "3ac307dd"}}}}});
  write_json((st / ".manifest.json").string(),
             {{"files", {"s.csv", "s_1.csv", "s.json"}}, {"records", {"s.json"}}});
  // And another killed before its commit point.
  put(out / ".staging-t" / "t.csv", "partial");
  { const OutputLock lock(out.string()); }
  EXPECT_EQ(get(out / "s_1.csv"), "new 1\n");
  EXPECT_FALSE(fs::exists(st));
  EXPECT_FALSE(fs::exists(out / ".staging-t"));
  EXPECT_FALSE(fs::exists(out / "t.csv"));
  std::ifstream f(out / "s.json");
  EXPECT_EQ(nlohmann::json::parse(f)["files"].size(), 2u);
  fs::remove_all(out);
}

TEST(ResultSet, AFolderAnotherRunHoldsIsRefused) {
  const fs::path out = fresh_dir("lock");
  const OutputLock first(out.string());
  try {
    const OutputLock second(out.string());
    FAIL() << "a held folder was accepted";
  } catch (const InputError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("in use by another mssfem run (pid " + std::to_string(::getpid())),
              std::string::npos)
        << m;
  }
  put(out / "file", "x");
  try {
    const OutputLock bad((out / "file" / "sub").string());
    FAIL() << "a folder under a file was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("cannot be created"), std::string::npos) << e.what();
  }
  fs::remove_all(out);
}
