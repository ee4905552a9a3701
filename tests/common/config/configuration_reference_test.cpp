// docs/configuration.md against the loader: the page documents exactly the keys that
// parseExperimentConfig accepts (experimentConfigKeys()), and the loader reads every key of
// that list.
//
// The page's rule: every table whose first column is headed "key" has, in the first cell of
// each row, one or more keys in backticks, written as their path (`model.Ja`,
// `lqg.process_noise.motor_input`, `ilc.we[].from`).
#include "config/experiment_config.hpp"

#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <fstream>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace flexarm {
namespace {

std::string readFile(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot read '" + path + "'");
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t");
  if (b == std::string::npos) return "";
  const auto e = s.find_last_not_of(" \t\r");
  return s.substr(b, e - b + 1);
}

// The cells of a Markdown table row "| a | b |" (an escaped "\|" stays inside its cell).
std::vector<std::string> cells(const std::string& line) {
  std::vector<std::string> out;
  std::string cell;
  for (std::size_t i = 1; i < line.size(); ++i) {  // line[0] is the leading '|'
    if (line[i] == '\\' && i + 1 < line.size() && line[i + 1] == '|') {
      cell += '|';
      ++i;
    } else if (line[i] == '|') {
      out.push_back(trim(cell));
      cell.clear();
    } else {
      cell += line[i];
    }
  }
  return out;
}

// Every `...` in text.
std::vector<std::string> backticked(const std::string& text) {
  std::vector<std::string> out;
  std::size_t pos = 0;
  while ((pos = text.find('`', pos)) != std::string::npos) {
    const std::size_t end = text.find('`', pos + 1);
    if (end == std::string::npos) break;
    out.push_back(text.substr(pos + 1, end - pos - 1));
    pos = end + 1;
  }
  return out;
}

struct DocumentedKey {
  std::string key;
  int line = 0;
};

// The keys of the tables headed "key", with the line each is documented on.
std::vector<DocumentedKey> documentedKeys(const std::string& markdown) {
  std::vector<DocumentedKey> out;
  std::istringstream in(markdown);
  std::string line;
  int number = 0;
  bool in_key_table = false;
  bool header = false;  // the previous line was a table's header (this one is its rule)
  bool in_table = false;
  while (std::getline(in, line)) {
    ++number;
    const std::string t = trim(line);
    if (t.empty() || t[0] != '|') {
      in_table = in_key_table = header = false;
      continue;
    }
    const std::vector<std::string> row = cells(t);
    if (!in_table) {  // a table's first row is its header
      in_table = true;
      header = true;
      in_key_table = !row.empty() && row[0] == "key";
      continue;
    }
    if (header) {  // the |---|---| rule
      header = false;
      continue;
    }
    if (!in_key_table || row.empty()) continue;
    for (const std::string& key : backticked(row[0])) out.push_back({key, number});
  }
  return out;
}

std::string docPath() { return std::string(FLEXARM_SOURCE_DIR) + "/docs/configuration.md"; }

TEST(ConfigurationReference, ParserReadsKeyTablesOnly) {
  const std::string md =
      "| key | what |\n"
      "|---|---|\n"
      "| `a.b` | x, not `c` |\n"
      "| `d.e`, `d.f` | y \\| z |\n"
      "\n"
      "| kind | what |\n"
      "|---|---|\n"
      "| `g` | not a key table |\n";
  const std::vector<DocumentedKey> keys = documentedKeys(md);
  ASSERT_EQ(keys.size(), 3u);
  EXPECT_EQ(keys[0].key, "a.b");
  EXPECT_EQ(keys[0].line, 3);
  EXPECT_EQ(keys[1].key, "d.e");
  EXPECT_EQ(keys[2].key, "d.f");
  EXPECT_EQ(keys[2].line, 4);
}

TEST(ConfigurationReference, DocumentsExactlyTheLoadersKeys) {
  const std::vector<DocumentedKey> documented = documentedKeys(readFile(docPath()));
  const std::vector<std::string> loader = experimentConfigKeys();
  ASSERT_FALSE(loader.empty());
  ASSERT_FALSE(documented.empty()) << docPath() << " has no table headed 'key'";

  const std::set<std::string> loader_set(loader.begin(), loader.end());
  EXPECT_EQ(loader_set.size(), loader.size()) << "experimentConfigKeys() lists a key twice";
  std::set<std::string> documented_set;
  for (const DocumentedKey& d : documented) {
    EXPECT_TRUE(documented_set.insert(d.key).second)
        << docPath() << ":" << d.line << ": `" << d.key << "` is documented twice";
    EXPECT_TRUE(loader_set.count(d.key))
        << docPath() << ":" << d.line << ": `" << d.key
        << "` is documented, but the loader (common/config/experiment_config.cpp) has no such key";
  }
  for (const std::string& key : loader)
    EXPECT_TRUE(documented_set.count(key))
        << "the loader accepts `" << key << "`, but " << docPath()
        << " does not document it (add a row to a table headed 'key')";
}

// The list is what the loader reads: every listed key, given a value that no key accepts
// (a mapping), is refused with a ConfigError naming that key.
YAML::Node paperConfig() {
  return YAML::Load(readFile(std::string(FLEXARM_SOURCE_DIR) + "/deploy/config/paper.yaml"));
}

std::vector<std::string> split(const std::string& path) {
  std::vector<std::string> parts;
  std::string part;
  std::istringstream in(path);
  while (std::getline(in, part, '.')) parts.push_back(part);
  return parts;
}

// Sets `path` ("simulator.model.Ja", "ilc.we[].from") in `root` to `value`; a list on the way
// ("we[]") becomes one valid window [{from: 0, to: 1, value: 1}] whose key is then set.
void setPath(YAML::Node root, const std::string& path, const YAML::Node& value) {
  YAML::Node node = root;
  const std::vector<std::string> parts = split(path);
  for (std::size_t i = 0; i + 1 < parts.size(); ++i) {
    std::string name = parts[i];
    const bool list = name.size() > 2 && name.compare(name.size() - 2, 2, "[]") == 0;
    if (list) {
      name.resize(name.size() - 2);
      node[name] = YAML::Load("[{from: 0.0, to: 1.0, value: 1.0}]");
      YAML::Node element = node[name][0];
      node.reset(element);
    } else {
      if (!node[name].IsMap()) node[name] = YAML::Node(YAML::NodeType::Map);
      YAML::Node child = node[name];
      node.reset(child);
    }
  }
  node[parts.back()] = value;
}

std::string emit(const YAML::Node& root) {
  YAML::Emitter e;
  e << root;
  return e.c_str();
}

TEST(ConfigurationReference, LoaderReadsEveryListedKey) {
  const YAML::Node bad = YAML::Load("{not_a_value: [1]}");
  for (const std::string& key : experimentConfigKeys()) {
    YAML::Node root = paperConfig();
    // A law's own section is read only with that law.
    if (key.rfind("ilc.heuristic.", 0) == 0) root["ilc"]["law"] = "heuristic";
    if (key.rfind("ilc.gradient.", 0) == 0) root["ilc"]["law"] = "gradient";
    if (key.rfind("ilc.constrained.", 0) == 0) root["ilc"]["law"] = "constrained";
    if (key.rfind("ilc.model_free.", 0) == 0) {  // its step is required: a valid one first
      root["ilc"]["law"] = "model_free";
      root["ilc"]["model_free"]["step"] = 1.0;
    }
    setPath(root, key, bad);
    try {
      (void)parseExperimentConfig(emit(root));
      ADD_FAILURE() << key << " = " << emit(bad) << " was accepted";
    } catch (const ConfigError& e) {
      std::string reported = e.key();  // "ilc.we[0].from" for the listed "ilc.we[].from"
      const std::size_t index = reported.find("[0]");
      if (index != std::string::npos) reported.replace(index, 3, "[]");
      EXPECT_EQ(reported, key) << e.what();
    } catch (const std::logic_error& e) {
      ADD_FAILURE() << key << ": " << e.what();
    }
  }
}

// Every section of the list parsed at once (paper.yaml plus the optional ones it leaves out):
// the loader's own check that each section reads exactly its listed keys runs for all of them.
TEST(ConfigurationReference, EverySectionParses) {
  YAML::Node root = paperConfig();
  setPath(root, "simulator.model.Ja", YAML::Node(0.1));
  setPath(root, "ilc.we[].from", YAML::Node(0.0));
  setPath(root, "ilc.wu[].from", YAML::Node(0.0));
  setPath(root, "estimator.fa", YAML::Node(0.09));
  root["ilc"]["law"] = "heuristic";
  setPath(root, "ilc.heuristic.gain", YAML::Node(3.0));
  try {
    const ExperimentConfig cfg = parseExperimentConfig(emit(root));
    EXPECT_DOUBLE_EQ(cfg.ilc.heuristic.gain, 3.0);
    EXPECT_DOUBLE_EQ(cfg.simulator.plant.Ja, 0.1);
    EXPECT_EQ(cfg.ilc.we.size(), 1u);
    EXPECT_EQ(cfg.ilc.wu.size(), 1u);
  } catch (const std::exception& e) {
    FAIL() << e.what();
  }
  // Each law's section goes with its law only: the gradient law's on its own.
  YAML::Node gradient = paperConfig();
  gradient["ilc"]["law"] = "gradient";
  setPath(gradient, "ilc.gradient.step", YAML::Node(0.5));
  try {
    EXPECT_DOUBLE_EQ(parseExperimentConfig(emit(gradient)).ilc.gradient.step, 0.5);
  } catch (const std::exception& e) {
    FAIL() << e.what();
  }
  YAML::Node constrained = paperConfig();
  constrained["ilc"]["law"] = "constrained";
  setPath(constrained, "ilc.constrained.margin", YAML::Node(0.1));
  try {
    EXPECT_DOUBLE_EQ(parseExperimentConfig(emit(constrained)).ilc.constrained.margin, 0.1);
  } catch (const std::exception& e) {
    FAIL() << e.what();
  }
}

}  // namespace
}  // namespace flexarm
