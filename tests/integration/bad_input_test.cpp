// Bad input to a service is a one-line error naming what and where, exit code 2 — never a
// crash or a hang (issue 2, "Bad input").
#include <gtest/gtest.h>
#include <stdlib.h>

#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <regex>
#include <string>
#include <utility>

#include "dozer_itest.hpp"

namespace dozer::itest {
namespace {

using std::chrono::milliseconds;

// A private scratch directory, removed at scope end.
class ScratchDir {
 public:
  ScratchDir() {
    std::string templ = "/tmp/dozer-itest-XXXXXX";
    if (::mkdtemp(templ.data()) == nullptr) {
      throw std::runtime_error("mkdtemp failed");
    }
    path_ = templ;
  }
  ~ScratchDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  std::string write(const std::string& name, const std::string& content) const {
    const auto file = path_ / name;
    std::ofstream(file) << content;
    return file.string();
  }
  std::string path(const std::string& name) const { return (path_ / name).string(); }

 private:
  std::filesystem::path path_;
};

struct BadInput {
  std::string name;
  // Given the scratch dir: extra arguments, extra environment, and what the error must name.
  std::function<void(const ScratchDir&, std::vector<std::string>& args,
                     std::vector<std::string>& env, std::vector<std::string>& must_name)>
      make;
};

const std::vector<BadInput>& bad_inputs() {
  static const std::vector<BadInput> cases = {
      {"MissingConfigFile",
       [](const ScratchDir& d, auto& args, auto&, auto& names) {
         args = {"--config", d.path("no-such.yaml")};
         names = {d.path("no-such.yaml")};
       }},
      {"MalformedYaml",
       [](const ScratchDir& d, auto& args, auto&, auto& names) {
         // Line 3 opens a flow sequence that never closes.
         const auto file = d.write("broken.yaml", "# broken on purpose\ndomain: 42\nlist: [1, 2\n");
         args = {"--config", file};
         names = {file};
       }},
      {"UnknownProfileName",
       [](const ScratchDir&, auto& args, auto&, auto& names) {
         args = {"--profile", "no_such_profile"};
         names = {"no_such_profile"};
       }},
      {"MissingProfileXml",
       [](const ScratchDir& d, auto& args, auto&, auto& names) {
         args = {"--profile-file", d.path("missing.xml")};
         names = {d.path("missing.xml")};
       }},
      {"MissingProfileXmlFromEnvironment",
       [](const ScratchDir& d, auto&, auto& env, auto& names) {
         env = {"DOZER_FASTDDS_PROFILE=" + d.path("missing-env.xml")};
         names = {d.path("missing-env.xml")};
       }},
      {"MalformedProfileXml",
       [](const ScratchDir& d, auto& args, auto&, auto& names) {
         const auto file = d.write("broken.xml", "<dds><profiles><participant profile_name=\n");
         args = {"--profile-file", file};
         names = {file};
       }},
      {"MachineProfileWithoutItsAddresses",
       [](const ScratchDir&, auto& args, auto&, auto& names) {
         args = {"--profile-file", source_path("deploy/fastdds/machine.xml")};
         names = {"DOZER_LOCAL_ADDRESS"};
       }},
  };
  return cases;
}

struct BadInputCase {
  const Service* service;
  std::size_t input;
};
void PrintTo(const BadInputCase& c, std::ostream* os) {
  *os << c.service->name << " / " << bad_inputs()[c.input].name;
}

class BadInputTest : public testing::TestWithParam<BadInputCase> {};

TEST_P(BadInputTest, IsAOneLineErrorWithExitCode2) {
  const Service& service = *GetParam().service;
  const BadInput& input = bad_inputs()[GetParam().input];
  ScratchDir dir;
  std::vector<std::string> args;
  std::vector<std::string> env;
  std::vector<std::string> must_name;
  input.make(dir, args, env, must_name);

  // Default config first; a later --config (if any) replaces it.
  std::vector<std::string> argv = service_command(service);
  if (!args.empty() && args[0] == "--config") {
    argv.resize(1);
  }
  argv.insert(argv.end(), args.begin(), args.end());

  NetNamespace ns("bad");
  Process p(service.name, argv, in_namespace(ns, env));
  const auto st = p.wait_exit(milliseconds(5000));
  ASSERT_TRUE(st.has_value()) << service.name << " hung on " << input.name;
  EXPECT_TRUE(st->exited) << st->describe();
  EXPECT_EQ(st->exit_code, 2) << st->describe();
  p.wait_drained(milliseconds(1000));

  std::vector<std::string> err_lines;
  for (const auto& line : p.lines()) {
    if (line.stream == Stream::kStderr && !line.text.empty()) {
      err_lines.push_back(line.text);
    }
  }
  ASSERT_EQ(err_lines.size(), 1U) << "expected a one-line error on stderr:\n" << p.text();
  for (const auto& what : must_name) {
    EXPECT_NE(err_lines[0].find(what), std::string::npos)
        << "error does not name '" << what << "': " << err_lines[0];
  }
  std::cout << service.name << " / " << input.name << ": " << err_lines[0] << "\n";
}

std::vector<BadInputCase> all_cases() {
  std::vector<BadInputCase> out;
  for (const Service* s : {&kMapping, &kControl}) {
    for (std::size_t i = 0; i < bad_inputs().size(); ++i) {
      out.push_back({s, i});
    }
  }
  return out;
}

INSTANTIATE_TEST_SUITE_P(Services, BadInputTest, testing::ValuesIn(all_cases()),
                         [](const testing::TestParamInfo<BadInputCase>& param_info) {
                           return std::string(param_info.param.service == &kMapping ? "Mapping"
                                                                              : "Control") +
                                  "_" + bad_inputs()[param_info.param.input].name;
                         });

// dozer-mapping started with `content` as its config file in a namespace of its own: expects
// exit code 2 and returns the file's path and what it wrote to stderr.
std::pair<std::string, std::string> mapping_config_error(const ScratchDir& dir, const std::string& name,
                                                         const std::string& content) {
  const auto file = dir.write(name, content);
  NetNamespace ns("badcfg");
  Process p("mapping", {binary("dozer-mapping"), "--config", file}, in_namespace(ns));
  const auto st = p.wait_exit(milliseconds(5000));
  EXPECT_TRUE(st.has_value()) << "dozer-mapping hung on " << name;
  if (st) {
    EXPECT_EQ(st->exit_code, 2) << st->describe();
  }
  p.wait_drained(milliseconds(1000));
  return {file, p.text(Stream::kStderr)};
}

TEST(BadInputTest, MalformedYamlErrorNamesTheLine) {
  ScratchDir dir;
  const auto [file, err] = mapping_config_error(dir, "tabbed.yaml", "domain: 42\n\tbad: indent\n");
  // "file:2" or "line 2": the tab on line 2 is what yaml-cpp rejects.
  EXPECT_TRUE(std::regex_search(err, std::regex(file + "(:2\\b|.*line 2\\b)"))) << err;
}


TEST(BadInputTest, MappingTileVariancePrecisionOutOfItsSetNamesKeyAndValue) {
  ScratchDir dir;
  const auto [file, err] = mapping_config_error(dir, "codes.yaml", "publish:\n  variance_codes_per_octave: 12\n");
  EXPECT_NE(err.find(file), std::string::npos) << err;
  EXPECT_NE(err.find("publish.variance_codes_per_octave"), std::string::npos) << err;
  EXPECT_NE(err.find("12"), std::string::npos) << err;
  EXPECT_NE(err.find("must be 8 or 16"), std::string::npos) << err;
}

TEST(BadInputTest, MappingStoreFolderThatCannotBeMadeNamesFileKeyAndValue) {
  ScratchDir dir;
  const auto blocker = dir.write("a-file", "not a folder\n");  // the store would go under a file
  const auto [file, err] =
      mapping_config_error(dir, "store.yaml", "store:\n  directory: " + blocker + "/map\n");
  EXPECT_NE(err.find(file), std::string::npos) << err;
  EXPECT_NE(err.find("store.directory = " + blocker + "/map"), std::string::npos) << err;
  EXPECT_NE(err.find("cannot create the folder"), std::string::npos) << err;
}

}  // namespace
}  // namespace dozer::itest
