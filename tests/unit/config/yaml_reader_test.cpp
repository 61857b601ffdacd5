// adapters/config/yaml_reader: the number, boolean, choice and path rules, and that every
// error names the key path, the value as written, the file and line, and what is allowed.
#include "adapters/config/yaml_reader.hpp"

#include <gtest/gtest.h>

#include <cstdio>
#include <string>
#include <vector>

#include "core/common/input_error.hpp"

namespace startrack::config {
namespace {

// The message of the InputError `read` throws, or "(no error)".
template <typename Read>
std::string error_of(Read&& read) {
  try {
    read();
  } catch (const InputError& e) {
    return e.what();
  }
  return "(no error)";
}

void expect_parts(const std::string& message, const std::vector<std::string>& parts) {
  for (const auto& part : parts) {
    EXPECT_NE(message.find(part), std::string::npos) << "\"" << part << "\" not in: " << message;
  }
}

MapReader reader(const std::string& text, const std::string& path = "section") {
  return MapReader(parse_yaml_text(text, "f.yaml"), path, Origin{"f.yaml", "/etc/st"});
}

TEST(NumberRules, RealsAreFiniteDecimals) {
  EXPECT_EQ(parse_real("2"), 2.0);
  EXPECT_EQ(parse_real("-0.5"), -0.5);
  EXPECT_EQ(parse_real("+1.5e-3"), 1.5e-3);
  for (const char* bad : {"", ".inf", "-.inf", ".nan", "nan", "inf", "1e400", "0x10", "2 s", "x"}) {
    EXPECT_FALSE(parse_real(bad).has_value()) << bad;
  }
  EXPECT_EQ(parse_integer("-12"), -12);
  EXPECT_EQ(parse_integer("+7"), 7);
  for (const char* bad : {"", "2.5", "1e3", "0x10", "99999999999999999999", "3 px"}) {
    EXPECT_FALSE(parse_integer(bad).has_value()) << bad;
  }
}

TEST(NumberRules, BoundsNameTheirInterval) {
  EXPECT_EQ(Bounds::closed(0, 64).text(), "[0, 64]");
  EXPECT_EQ(Bounds::open(0, 120).text(), "(0, 120)");
  EXPECT_EQ(Bounds::above(0, 3600).text(), "(0, 3600]");
  EXPECT_EQ(Bounds::below(-0.5, 1023.5).text(), "[-0.5, 1023.5)");
  EXPECT_EQ(Bounds::positive().text(), "> 0");
  EXPECT_TRUE(Bounds::above(0, 1).contains(1.0));
  EXPECT_FALSE(Bounds::above(0, 1).contains(0.0));
  EXPECT_FALSE(Bounds::below(0, 1).contains(1.0));
}

TEST(MapReader, ReadsTypedValues) {
  MapReader r = reader(
      "a: 2.5\nn: 12\nbig: 1e3\nyes: true\nno: False\nname: beta\npath: data/x.bin\n"
      "inner: {k: 1}\n");
  EXPECT_EQ(r.real("a"), 2.5);
  EXPECT_EQ(r.integer("n", 0, 100), 12);
  EXPECT_EQ(r.integer("big", 0, 5000), 1000);  // a whole real is an integer
  EXPECT_EQ(r.boolean("yes"), true);
  EXPECT_EQ(r.boolean("no"), false);
  EXPECT_EQ(r.choice("name", {"alpha", "beta"}), 1u);
  EXPECT_EQ(r.path("path"), std::filesystem::path("/etc/st/data/x.bin"));
  MapReader inner = r.map("inner");
  EXPECT_EQ(inner.key_path(), "section.inner");
  EXPECT_EQ(inner.integer("k", 0, 1), 1);
  inner.finish();
  EXPECT_FALSE(r.real("absent").has_value());
  EXPECT_FALSE(r.map("absent_map").has("x"));
  r.finish();
}

TEST(MapReader, EveryErrorNamesKeyPathValueFileAndLine) {
  const std::string text = "a: 1\nn: 2.5\nflag: perhaps\nname: gamma\nlist: [1]\nf: x\n";
  expect_parts(error_of([&] { reader(text).integer("n", 0, 64); }),
               {"section.n '2.5' (from f.yaml line 2)", "must be an integer in [0, 64]"});
  expect_parts(error_of([&] { reader(text).boolean("flag"); }),
               {"section.flag 'perhaps' (from f.yaml line 3)", "true or false"});
  expect_parts(error_of([&] {
                 reader(text).choice("name", {"alpha", "beta"});
               }),
               {"section.name 'gamma' (from f.yaml line 4)", "is not one of alpha, beta"});
  expect_parts(error_of([&] { reader(text).real("list"); }),
               {"section.list (a list) (from f.yaml line 5)", "finite number"});
  expect_parts(error_of([&] { reader(text).real("a", Bounds::above(1.0, 2.0), "s", "why"); }),
               {"section.a '1' (from f.yaml line 1)", "is outside (1, 2] s (why)"});
  expect_parts(error_of([&] { reader(text).existing_file("f"); }),
               {"section.f 'x' (from f.yaml line 6)", "/etc/st/x"});
  expect_parts(error_of([&] { reader(text).fail_missing("b", "needed"); }),
               {"section.b (in f.yaml line 1) is missing: needed"});
}

// An integer far out of range is judged by its range, not only by its form.
TEST(MapReader, IntegerOutOfRangeStatesTheRange) {
  for (const char* value : {"1e23", "99999999999999999999", "-5", "65"}) {
    SCOPED_TRACE(value);
    const std::string message =
        error_of([&] { reader(std::string("n: ") + value + "\n").integer("n", 0, 64); });
    expect_parts(message,
                 {std::string("section.n '") + value + "'", "line 1", "is outside [0, 64]"});
  }
}

TEST(MapReader, UnknownAndRepeatedKeysAreRefusedWithTheKnownOnes) {
  MapReader r = reader("alpha: 1\nbeta: 2\ngama: 3\n");
  (void)r.real("alpha");
  (void)r.real("beta");
  (void)r.has("gamma");
  expect_parts(error_of([&] { r.finish(); }),
               {"'section.gama' (from f.yaml line 3)", "unknown", "known: alpha, beta, gamma"});
  expect_parts(error_of([&] {
                 reader("alpha: 1\ngama: 3\n").allow({"alpha", "gamma"});
               }),
               {"'section.gama'", "line 2", "known: alpha, gamma"});
  expect_parts(error_of([&] { reader("alpha: 1\nalpha: 2\n"); }),
               {"'section.alpha'", "line 2", "twice"});
  expect_parts(error_of([&] { reader("- 1\n- 2\n"); }), {"section (a list)", "map"});
  expect_parts(error_of([&] { reader("a: {b: 1}\n").map("a").fail_here("is wrong"); }),
               {"section.a (from f.yaml line 1) is wrong"});
}

TEST(YamlFiles, SyntaxErrorsNameLineAndColumn) {
  expect_parts(error_of([] { parse_yaml_text("a: [1, 2\n", "x.yaml"); }),
               {"x.yaml line ", " column ", "not valid YAML"});
  expect_parts(error_of([] { parse_yaml_text("a: 1\n---\nb: 2\n", "x.yaml"); }),
               {"x.yaml", "2 YAML documents"});
  expect_parts(error_of([] { load_yaml_file("/nonexistent/x.yaml"); }),
               {"/nonexistent/x.yaml", "cannot be read"});
}

// Invalid YAML on which yaml-cpp 0.7 loops for ever (tests/fuzz/regressions/daemon_config) is
// refused by the libyaml gate, naming line and column; so are hostile shapes a configuration
// never needs: deep nesting, many aliases, a huge or non-regular file.
TEST(YamlFiles, InvalidAndHostileDocumentsAreRefusedBeforeYamlCpp) {
  for (const char* looping : {",", " , x", "[a], b", "{a: 1}, b"}) {
    expect_parts(error_of([&] { parse_yaml_text(looping, "x.yaml"); }),
                 {"x.yaml line 1 column ", "not valid YAML"});
  }
  // libyaml reads these as one scalar (the ',' line continues it); yaml-cpp's LoadAll looped
  // on them. One document is read, with Load, and the call returns.
  for (const char* continued : {"! a\n,b", "&x a\n, b"}) {
    EXPECT_TRUE(parse_yaml_text(continued, "x.yaml").IsScalar()) << continued;
  }
  std::string deep(65, '[');
  deep += std::string(65, ']');
  expect_parts(error_of([&] { parse_yaml_text(deep, "x.yaml"); }),
               {"x.yaml line 1 column 65", "nested deeper than 64 levels"});
  std::string nested(64, '[');
  nested += std::string(64, ']');
  EXPECT_NO_THROW(parse_yaml_text(nested, "x.yaml"));
  std::string aliases = "a: &x 1\nb: [";
  for (int i = 0; i < 65; ++i) aliases += "*x, ";
  aliases += "*x]\n";
  expect_parts(error_of([&] { parse_yaml_text(aliases, "x.yaml"); }),
               {"x.yaml line 2 column ", "more than 64 aliases"});
  expect_parts(error_of([] { load_yaml_file("/tmp"); }), {"/tmp is not a regular file"});
  const std::string big = ::testing::TempDir() + "/big.yaml";
  {
    std::FILE* out = std::fopen(big.c_str(), "w");
    ASSERT_NE(out, nullptr);
    const std::string line = "# " + std::string(1000, 'x') + "\n";
    for (int i = 0; i < 1100; ++i) std::fputs(line.c_str(), out);
    std::fclose(out);
  }
  expect_parts(error_of([&] { load_yaml_file(big); }), {big, "larger than 1024 KiB"});
  std::remove(big.c_str());
}

}  // namespace
}  // namespace startrack::config
