// config/default.yaml must name every parameter (it is the documented reference) and load
// without error; the loader must reject typos and wrong types.
#include "thin_wire_vo/config/config.h"

#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

namespace {

std::string readFile(const std::string& path) {
  std::ifstream f(path);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

TEST(Config, DefaultYamlLoadsAndDocumentsEveryParameter) {
  const std::string path = std::string(TWV_SOURCE_DIR) + "/config/default.yaml";
  twv::PipelineParams p;
  std::string err;
  ASSERT_TRUE(twv::loadParamsYaml(path, &p, &err)) << err;
  const std::string text = readFile(path);
  for (const std::string& name : twv::paramNames(p)) {
    const std::string key = name.substr(name.find('/') + 1) + ":";
    EXPECT_NE(text.find(key), std::string::npos) << "config/default.yaml lacks " << name;
  }
}

TEST(Config, DefaultYamlValuesEqualCompiledDefaults) {
  const std::string path = std::string(TWV_SOURCE_DIR) + "/config/default.yaml";
  twv::PipelineParams loaded, compiled;
  std::string err;
  ASSERT_TRUE(twv::loadParamsYaml(path, &loaded, &err)) << err;
  EXPECT_EQ(twv::dumpParamsYaml(loaded), twv::dumpParamsYaml(compiled));
}

TEST(Config, RejectsUnknownKeyAndWrongType) {
  twv::PipelineParams p;
  std::string err;
  EXPECT_FALSE(twv::loadParamsYamlString("edges:\n  sigma_zero: 1.0\n", &p, &err));
  EXPECT_NE(err.find("sigma_zero"), std::string::npos);
  EXPECT_FALSE(twv::loadParamsYamlString("edges:\n  target_points: many\n", &p, &err));
  EXPECT_FALSE(twv::loadParamsYamlString("[1, 2]", &p, &err));
  EXPECT_FALSE(twv::loadParamsYaml("/nonexistent/file.yaml", &p, &err));
}

TEST(Config, OverridesOnlyNamedFields) {
  twv::PipelineParams p;
  std::string err;
  ASSERT_TRUE(twv::loadParamsYamlString("edges:\n  sigma1: 2.5\n", &p, &err)) << err;
  EXPECT_DOUBLE_EQ(p.edges.sigma1, 2.5);
  EXPECT_DOUBLE_EQ(p.edges.sigma0, twv::EdgeParams().sigma0);
}

}  // namespace
