// The bad-input corpus (tests/bad_inputs/cases.toml): each case runs the `concal` executable on a
// copy of the corpus and checks the README's contract for it: the exit status, exactly one line
// "concal: error: ..." saying what the case expects, the inputs as they were, and no output but
// what the case says a failed run writes.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <toml++/toml.h>
#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "temp_dir.hpp"

namespace {

namespace fs = std::filesystem;

const fs::path kCorpus = fs::path(CONCAL_SOURCE_DIR) / "tests" / "bad_inputs";

struct BadInput {
  std::string name, args, says;
  int exit_code = 1;
  std::set<std::string> writes;  // paths under {out} a failed run leaves (a numerical failure's)
};

std::vector<BadInput> load_cases() {
  std::vector<BadInput> cases;
  const toml::table manifest = toml::parse_file((kCorpus / "cases.toml").string());
  for (const toml::node& node : *manifest["case"].as_array()) {
    const toml::table& t = *node.as_table();
    BadInput c;
    c.name = t["name"].value_or(std::string());
    c.args = t["args"].value_or(std::string());
    c.says = t["says"].value_or(std::string());
    c.exit_code = t["exit"].value_or(1);
    if (const toml::array* writes = t["writes"].as_array()) {
      for (const toml::node& w : *writes) c.writes.insert(w.value_or(std::string()));
    }
    cases.push_back(std::move(c));
  }
  return cases;
}

std::string replace_all(std::string text, const std::string& from, const std::string& to) {
  for (auto at = text.find(from); at != std::string::npos; at = text.find(from, at + to.size())) {
    text.replace(at, from.size(), to);
  }
  return text;
}

std::string contents(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}

// Every file under `root`, as paths relative to it.
std::set<std::string> files_under(const fs::path& root) {
  std::set<std::string> files;
  for (const auto& entry : fs::recursive_directory_iterator(root)) {
    if (!entry.is_directory()) files.insert(fs::relative(entry.path(), root).string());
  }
  return files;
}

class BadInputCorpus : public concal::testing_support::TempDir,
                       public testing::WithParamInterface<BadInput> {};

TEST_P(BadInputCorpus, FailsByTheContractWithoutTouchingFiles) {
  const BadInput& c = GetParam();
  const fs::path in = dir_ / "in", out = dir_ / "out";
  fs::copy(kCorpus, in, fs::copy_options::recursive);
  fs::create_directories(out);
  const auto substitute = [&](std::string text) {
    text = replace_all(text, "{in}", in.string());
    text = replace_all(text, "{out}", out.string());
    return replace_all(text, "{data}", std::string(CONCAL_SOURCE_DIR) + "/data");
  };

  const std::string command = std::string(CONCAL_BINARY) + " " + substitute(c.args) + " 2>&1";
  FILE* pipe = popen(command.c_str(), "r");
  ASSERT_NE(pipe, nullptr);
  std::string output;
  std::array<char, 4096> buffer{};
  while (fgets(buffer.data(), buffer.size(), pipe)) output += buffer.data();
  const int status = pclose(pipe);

  ASSERT_TRUE(WIFEXITED(status)) << c.args << ": ended by a signal\n" << output;
  EXPECT_EQ(WEXITSTATUS(status), c.exit_code) << c.args << "\n" << output;
  std::vector<std::string> errors;
  std::istringstream lines(output);
  for (std::string line; std::getline(lines, line);) {
    if (line.rfind("concal: error: ", 0) == 0) errors.push_back(line);
  }
  ASSERT_EQ(errors.size(), 1u) << c.args << "\n" << output;
  EXPECT_NE(errors[0].find(substitute(c.says)), std::string::npos)
      << c.args << "\nexpected it to say: " << substitute(c.says) << "\n"
      << errors[0];

  EXPECT_EQ(files_under(in), files_under(kCorpus)) << c.args << ": files appeared beside the input";
  for (const std::string& file : files_under(kCorpus)) {
    EXPECT_EQ(contents(in / file), contents(kCorpus / file))
        << c.args << ": " << file << " changed";
  }
  EXPECT_EQ(files_under(out), c.writes) << c.args;
}

INSTANTIATE_TEST_SUITE_P(Cases, BadInputCorpus, testing::ValuesIn(load_cases()),
                         [](const testing::TestParamInfo<BadInput>& param) {
                           return param.param.name;
                         });

// The corpus holds the breadth: at least 40 files and option sets, each case named once.
TEST(BadInputCorpus, HoldsAtLeastFortyDistinctCases) {
  const auto cases = load_cases();
  std::set<std::string> names;
  for (const auto& c : cases) names.insert(c.name);
  EXPECT_GE(cases.size(), 40u);
  EXPECT_EQ(names.size(), cases.size());
}

}  // namespace
