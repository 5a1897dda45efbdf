// The study: its JSON form (study/study_json.hpp), validation (study/study_validation.hpp),
// expansion into runs and the canonical run hash (study/study_runs.hpp).
#include <google/protobuf/util/message_differencer.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <fstream>
#include <functional>
#include <limits>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "protocol/sample.hpp"
#include "study/sha256.hpp"
#include "study/study_json.hpp"
#include "study/study_runs.hpp"
#include "study/study_validation.hpp"

namespace granular {
namespace {

using granular::v1::Study;

constexpr double kNan = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

// Every field given, none at its default.
constexpr const char* kFullCamel = R"({
  "name": "elongation sweep",
  "description": "case A, three spans, two replicates",
  "case": "A",
  "sizeSpans": [0, 0.5, 0.9],
  "lambdaMin": 1.5,
  "lambdaMax": 4,
  "particles": 2000,
  "friction": 0.5,
  "wallFriction": 0.3,
  "inertialNumber": 0.002,
  "pressure": 2,
  "targetStrain": 3,
  "seeds": [7, 8],
  "solver": {"timeStep": 0.001, "tolerance": 0.0001, "maxIterations": 5000, "theta": 0.6,
             "method": "anderson"},
  "output": {"outputEveryStrain": 0.02, "checkpointEveryStrain": 0.2}
})";

// The same study, with the .proto names, other key order and other number spellings.
constexpr const char* kFullSnake = R"({"output":{"checkpoint_every_strain":2e-1,
  "output_every_strain":0.020},"solver":{"method":"anderson","theta":0.6,"max_iterations":5000,"tolerance":1e-4,
  "time_step":1E-3},"seeds":["7","8"],"target_strain":3.0,"pressure":2,"inertial_number":2e-3,
  "wall_friction":0.3,"friction":0.5,"particles":2000,"lambda_max":4.0,"lambda_min":1.5,
  "size_spans":[0.0,5e-1,0.9],"case":"A","description":"case A, three spans, two replicates",
  "name":"elongation sweep"})";

constexpr const char* kCustom = R"({
  "case": "CUSTOM",
  "sizeSpans": [0.3],
  "customLambda": [{"u": 0, "lambda": 3}, {"u": 0.5, "lambda": 1}, {"u": 1, "lambda": 5}]
})";

constexpr const char* kMinimal = R"({"case": "B", "sizeSpans": [0.3]})";

bool equal(const Study& a, const Study& b) {
  return google::protobuf::util::MessageDifferencer::Equals(a, b);
}

// Runs `f`, expects a StudyError, and returns it (field "<none thrown>" when none was).
StudyError refusal(const std::function<void()>& f) {
  try {
    f();
  } catch (const StudyError& e) {
    return e;
  }
  ADD_FAILURE() << "no StudyError thrown";
  return StudyError("<none thrown>", "");
}

// ---------------------------------------------------------------------------------------------
// JSON

TEST(StudyJson, FullStudyParses) {
  const Study s = parse_study_json(kFullCamel);
  EXPECT_EQ(s.name(), "elongation sweep");
  EXPECT_EQ(s.description(), "case A, three spans, two replicates");
  EXPECT_EQ(s.case_(), Study::A);
  ASSERT_EQ(s.size_spans_size(), 3);
  EXPECT_EQ(s.size_spans(0), 0.0);
  EXPECT_EQ(s.size_spans(1), 0.5);
  EXPECT_EQ(s.size_spans(2), 0.9);
  EXPECT_EQ(s.lambda_min(), 1.5);
  EXPECT_EQ(s.lambda_max(), 4.0);
  EXPECT_EQ(s.particles(), 2000);
  EXPECT_EQ(s.friction(), 0.5);
  EXPECT_EQ(s.wall_friction(), 0.3);
  EXPECT_EQ(s.inertial_number(), 0.002);
  EXPECT_EQ(s.pressure(), 2.0);
  EXPECT_EQ(s.target_strain(), 3.0);
  ASSERT_EQ(s.seeds_size(), 2);
  EXPECT_EQ(s.seeds(0), 7u);
  EXPECT_EQ(s.seeds(1), 8u);
  EXPECT_EQ(s.solver().time_step(), 0.001);
  EXPECT_EQ(s.solver().tolerance(), 0.0001);
  EXPECT_EQ(s.solver().max_iterations(), 5000);
  EXPECT_EQ(s.solver().theta(), 0.6);
  EXPECT_EQ(s.output().output_every_strain(), 0.02);
  EXPECT_EQ(s.output().checkpoint_every_strain(), 0.2);
  EXPECT_NO_THROW(validate_study(s));
}

TEST(StudyJson, SnakeCaseAndCamelCaseAreTheSame) {
  const Study camel = parse_study_json(kFullCamel);
  const Study snake = parse_study_json(kFullSnake);
  EXPECT_TRUE(equal(camel, snake)) << camel.DebugString() << "\nvs\n" << snake.DebugString();
  // Mixed spellings in one study.
  const Study mixed = parse_study_json(
      R"({"case":"B","size_spans":[0.3],"wallFriction":0.2,"solver":{"time_step":0.001,"maxIterations":7}})");
  EXPECT_EQ(mixed.size_spans(0), 0.3);
  EXPECT_EQ(mixed.wall_friction(), 0.2);
  EXPECT_EQ(mixed.solver().time_step(), 0.001);
  EXPECT_EQ(mixed.solver().max_iterations(), 7);
}

TEST(StudyJson, RoundTrips) {
  for (const char* json : {kFullCamel, kCustom, kMinimal}) {
    const Study s = parse_study_json(json);
    const std::string written = study_to_json(s);
    const Study back = parse_study_json(written);
    EXPECT_TRUE(equal(s, back)) << written;
    EXPECT_EQ(study_to_json(back), written);
  }
  const std::string written = study_to_json(parse_study_json(kFullCamel));
  EXPECT_NE(written.find("\"sizeSpans\""), std::string::npos) << written;
  EXPECT_NE(written.find("\"timeStep\""), std::string::npos) << written;
  EXPECT_NE(written.find("\"case\": \"A\""), std::string::npos) << written;
  EXPECT_EQ(written.find("size_spans"), std::string::npos) << written;
  const std::string custom = study_to_json(parse_study_json(kCustom));
  EXPECT_NE(custom.find("\"u\": 0"), std::string::npos) << custom;  // a given 0 is written
}

TEST(StudyJson, CaseNames) {
  EXPECT_EQ(parse_study_json(R"({"case":"A"})").case_(), Study::A);
  EXPECT_EQ(parse_study_json(R"({"case":"B"})").case_(), Study::B);
  EXPECT_EQ(parse_study_json(R"({"case":"CUSTOM"})").case_(), Study::CUSTOM);
  EXPECT_EQ(
      study_to_json(parse_study_json(kCustom)).find("\"case\": \"CUSTOM\"") == std::string::npos,
      false);
}

TEST(StudyJson, UnsetIsNotZero) {
  const Study s = parse_study_json(kMinimal);
  EXPECT_FALSE(s.has_lambda_min());
  EXPECT_FALSE(s.has_lambda_max());
  EXPECT_FALSE(s.has_particles());
  EXPECT_FALSE(s.has_friction());
  EXPECT_FALSE(s.has_wall_friction());
  EXPECT_FALSE(s.has_inertial_number());
  EXPECT_FALSE(s.has_pressure());
  EXPECT_FALSE(s.has_target_strain());
  EXPECT_FALSE(s.has_solver());
  EXPECT_FALSE(s.has_output());
  // An explicit 0 is kept as given (and then refused by validation).
  const Study zero =
      parse_study_json(R"({"case":"B","sizeSpans":[0.3],"friction":0,"solver":{"theta":0}})");
  EXPECT_TRUE(zero.has_friction());
  EXPECT_EQ(zero.friction(), 0.0);
  EXPECT_TRUE(zero.solver().has_theta());
  EXPECT_FALSE(zero.solver().has_time_step());
  // null means not given.
  const Study null = parse_study_json(R"({"case":"B","sizeSpans":[0.3],"pressure":null})");
  EXPECT_FALSE(null.has_pressure());
}

struct BadJson {
  std::string json;
  std::string field;     // expected StudyError::field
  std::string contains;  // must appear in the message
};

TEST(StudyJson, MalformedAndUnknownRefused) {
  const std::vector<BadJson> table = {
      // Not JSON, or not an object.
      {R"({"case":"A",)", "", "Unexpected end of string"},
      {"", "", "invalid study JSON"},
      {"   ", "", "invalid study JSON"},
      {"[]", "", "invalid study JSON: Root element must be a message"},
      {"42", "", "invalid study JSON"},
      {R"({"case":"A"} trailing)", "", "Parsing terminated before end of input"},
      {R"({"case":"A" /* comment */})", "", "invalid study JSON"},
      {R"({case:"A"})", "", "parse error"},  // unquoted key: protobuf takes it, JSON does not
      {R"({'case':'A'})", "", "a single quote at byte 1"},  // single quotes, likewise
      {R"({"pressure":1e400})", "", "exceeds the range of double"},
      {R"({"name":"\ud800"})", "", "surrogate"},
      // Unknown fields.
      {R"({"case":"A","bogus":1})", "bogus", "Cannot find field"},
      {R"({"case":"A","Case":"B"})", "Case", "Cannot find field"},
      {R"({"case":"A","size_Spans":[0.1]})", "size_Spans", "Cannot find field"},
      {R"({"solver":{"bogus":1}})", "solver.bogus", "Cannot find field"},
      {R"({"output":{"outputEvery":1}})", "output.outputEvery", "Cannot find field"},
      {R"({"customLambda":[{"u":0,"bogus":1}]})", "custom_lambda[0].bogus", "Cannot find field"},
      // Wrong types and out-of-type values: protobuf's message, with the field's path.
      {R"({"sizeSpans":[0.1,"x"]})", "size_spans[1]", "invalid value \"x\""},
      {R"({"size_spans":[0.1,true]})", "size_spans[1]", "invalid value true"},
      {R"({"solver":{"timeStep":"abc"}})", "solver.time_step", "invalid value \"abc\""},
      {R"({"solver":{"time_step":true}})", "solver.time_step", "invalid value true"},
      {R"({"case":"D"})", "case", "invalid value \"D\""},
      {R"({"case":"a"})", "case", "invalid value \"a\""},
      {R"({"case":true})", "case", "invalid value"},
      {R"({"particles":1.5})", "particles", "invalid value 1.5"},
      {R"({"particles":1e12})", "particles", "invalid value"},
      {R"({"particles":"many"})", "particles", "invalid value \"many\""},
      {R"({"seeds":[-1]})", "seeds[0]", "invalid value -1"},
      {R"({"seeds":[1,2.5]})", "seeds[1]", "invalid value 2.5"},
      {R"({"customLambda":[{"u":0,"lambda":1},{"u":"x"}]})", "custom_lambda[1].u",
       "invalid value \"x\""},
      {R"({"name":5})", "name", "invalid value 5"},
      {R"({"solver":[]})", "solver", "not repeating"},
      {R"({"solver":5})", "solver", ""},
      // Leniencies of protobuf's parser refused by the strict pass.
      {R"({"case":"A","case":"B"})", "case", "given twice"},
      {R"({"sizeSpans":[0.1],"size_spans":[0.2]})", "size_spans", "given twice"},
      // (an optional field given twice is refused by protobuf already)
      {R"({"solver":{"timeStep":0.1,"time_step":0.2}})", "solver.time_step", "already set"},
      {R"({"particles":100,"particles":200})", "particles", "already set"},
      {R"({"customLambda":[{"u":0,"u":1}]})", "custom_lambda[0].u", "already set"},
      {R"({"customLambda":[{"u":0}],"custom_lambda":[{"u":1}]})", "custom_lambda", "given twice"},
      {R"({"seeds":[1],"seeds":[2]})", "seeds", "given twice"},
      {R"({"name":"a","name":"b"})", "name", "given twice"},
      {R"({"pressure":null,"pressure":2})", "pressure", "given twice"},
      {R"({"sizeSpans":[0.1,null]})", "size_spans[1]", "null"},
      {R"({"customLambda":[{"u":0,"lambda":1},null]})", "custom_lambda[1]", "null"},
      {R"({"sizeSpans":0.5})", "size_spans", "must be a list"},
      {R"({"seeds":3})", "seeds", "must be a list"},
      {R"({"customLambda":{"u":0,"lambda":1}})", "custom_lambda", "must be a list"},
  };
  for (const auto& bad : table) {
    SCOPED_TRACE(bad.json);
    const StudyError e = refusal([&] { parse_study_json(bad.json); });
    EXPECT_EQ(e.field, bad.field) << e.what();
    EXPECT_NE(std::string(e.what()).find(bad.contains), std::string::npos) << e.what();
  }
}

TEST(StudyJson, StudyErrorIsInvalidArgument) {
  try {
    parse_study_json("{");
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("invalid study JSON"), std::string::npos);
  }
}

// ---------------------------------------------------------------------------------------------
// Defaults

TEST(StudyDefaults, AreThoseOfRunParams) {
  const std::vector<RunParams> runs = expand_runs(parse_study_json(kMinimal));
  ASSERT_EQ(runs.size(), 1u);
  const RunParams& r = runs[0];
  EXPECT_EQ(r.shape_case, ShapeCase::B);
  EXPECT_EQ(r.size_span, 0.3);
  EXPECT_EQ(r.lambda_min, 1.0);
  EXPECT_EQ(r.lambda_max, 5.0);
  EXPECT_TRUE(r.custom_lambda.empty());
  EXPECT_EQ(r.particles, 1000);
  EXPECT_EQ(r.seed, 1u);
  EXPECT_EQ(r.friction, 0.4);
  EXPECT_EQ(r.wall_friction, 0.4);
  EXPECT_EQ(r.inertial_number, 1e-3);
  EXPECT_EQ(r.pressure, 1.0);
  EXPECT_EQ(r.target_strain, 4.0);
  EXPECT_EQ(r.time_step, 2e-3);
  EXPECT_EQ(r.tolerance, 1.666e-4);
  EXPECT_EQ(r.max_iterations, 10000);
  EXPECT_EQ(r.theta, 0.5);
  EXPECT_EQ(r.output_every_strain, 0.01);
  EXPECT_EQ(r.checkpoint_every_strain, 0.1);
}

TEST(StudyDefaults, PartialSubMessagesKeepTheOtherDefaults) {
  const std::vector<RunParams> runs = expand_runs(parse_study_json(
      R"({"case":"A","sizeSpans":[0.2],"solver":{"theta":1},"output":{"checkpointEveryStrain":1}})"));
  ASSERT_EQ(runs.size(), 1u);
  EXPECT_EQ(runs[0].theta, 1.0);
  EXPECT_EQ(runs[0].time_step, 2e-3);
  EXPECT_EQ(runs[0].tolerance, 1.666e-4);
  EXPECT_EQ(runs[0].max_iterations, 10000);
  EXPECT_EQ(runs[0].checkpoint_every_strain, 1.0);
  EXPECT_EQ(runs[0].output_every_strain, 0.01);
}

TEST(StudyDefaults, WithDefaultsFillsEveryUnsetField) {
  const Study s = with_defaults(parse_study_json(kMinimal));
  EXPECT_EQ(s.lambda_min(), 1.0);
  EXPECT_EQ(s.lambda_max(), 5.0);
  EXPECT_EQ(s.particles(), 1000);
  EXPECT_EQ(s.friction(), 0.4);
  EXPECT_EQ(s.wall_friction(), 0.4);
  EXPECT_EQ(s.inertial_number(), 1e-3);
  EXPECT_EQ(s.pressure(), 1.0);
  EXPECT_EQ(s.target_strain(), 4.0);
  ASSERT_EQ(s.seeds_size(), 1);
  EXPECT_EQ(s.seeds(0), 1u);
  EXPECT_TRUE(s.solver().has_time_step());
  EXPECT_EQ(s.solver().time_step(), 2e-3);
  EXPECT_EQ(s.solver().tolerance(), 1.666e-4);
  EXPECT_EQ(s.solver().max_iterations(), 10000);
  EXPECT_EQ(s.solver().theta(), 0.5);
  EXPECT_EQ(s.solver().method(), "anderson");
  EXPECT_EQ(s.output().output_every_strain(), 0.01);
  EXPECT_EQ(s.output().checkpoint_every_strain(), 0.1);
  // Given values stay; the result expands to the same runs.
  const Study full = parse_study_json(kFullCamel);
  EXPECT_TRUE(equal(with_defaults(full), full));
  const auto a = expand_runs(parse_study_json(kMinimal));
  const auto b = expand_runs(s);
  ASSERT_EQ(a.size(), b.size());
  EXPECT_EQ(canonical_run_hash(a[0]), canonical_run_hash(b[0]));
}

// ---------------------------------------------------------------------------------------------
// Validation

struct BadStudy {
  std::string field;  // expected StudyError::field; must also appear in the message
  std::string got;    // the bad value as printed: "(got <got>)" must appear in the message
  std::function<void(Study&)> spoil;
};

void set_psd(Study& s, std::vector<std::pair<double, double>> points) {
  s.clear_psd();
  for (const auto& [u, passing] : points) {
    auto* p = s.add_psd();
    p->set_u(u);
    p->set_passing(passing);
  }
}

void set_custom(Study& s, std::vector<std::pair<double, double>> points) {
  s.set_case_(Study::CUSTOM);
  s.clear_custom_lambda();
  for (const auto& [u, lambda] : points) {
    auto* p = s.add_custom_lambda();
    p->set_u(u);
    p->set_lambda(lambda);
  }
}

TEST(StudyValidation, GoodStudiesPass) {
  EXPECT_NO_THROW(validate_study(parse_study_json(kFullCamel)));
  EXPECT_NO_THROW(validate_study(parse_study_json(kCustom)));
  EXPECT_NO_THROW(validate_study(parse_study_json(kMinimal)));
}

TEST(StudyValidation, BoundaryValuesPass) {
  Study s = parse_study_json(kMinimal);
  s.clear_size_spans();
  s.add_size_spans(0.0);
  s.add_size_spans(0.95);
  s.set_lambda_min(1.0);
  s.set_lambda_max(10.0);
  s.set_particles(200000);
  s.set_friction(0.0);
  s.set_wall_friction(10.0);
  s.set_inertial_number(1.0);
  s.set_target_strain(100.0);
  s.add_seeds(0);
  s.add_seeds(std::numeric_limits<std::uint64_t>::max());
  s.mutable_solver()->set_time_step(1.0);
  s.mutable_solver()->set_tolerance(1e-12);
  s.mutable_solver()->set_max_iterations(1);
  s.mutable_solver()->set_theta(0.5);
  s.mutable_output()->set_output_every_strain(100.0);
  s.mutable_output()->set_checkpoint_every_strain(1e-9);
  EXPECT_NO_THROW(validate_study(s));
  // The fewest particles, with grains that 50 of them can represent: equal disks.
  s.clear_size_spans();
  s.add_size_spans(0.0);
  s.set_particles(50);
  s.set_lambda_max(1.0);
  EXPECT_NO_THROW(validate_study(s));
  s.set_lambda_max(10.0);
  s.add_size_spans(0.95);
  s.set_particles(200000);
  s.set_friction(10.0);
  s.set_wall_friction(0.0);
  s.set_lambda_max(1.0);  // == lambda_min
  s.mutable_solver()->set_max_iterations(10000000);
  s.mutable_solver()->set_theta(1.0);
  EXPECT_NO_THROW(validate_study(s));
  set_custom(s, {{0.0, 1.0}, {1.0, 10.0}});
  EXPECT_NO_THROW(validate_study(s));
  set_custom(s, {{0.5, 2.0}});  // one point: a constant lambda
  EXPECT_NO_THROW(validate_study(s));
}

TEST(StudyValidation, EveryRuleRefusedNamingTheField) {
  const std::vector<BadStudy> table = {
      {"case", "none", [](Study& s) { s.clear_case_(); }},
      {"case", "7", [](Study& s) { s.set_case_(static_cast<Study::ShapeCase>(7)); }},
      {"case", "-1", [](Study& s) { s.set_case_(static_cast<Study::ShapeCase>(-1)); }},
      {"size_spans", "none", [](Study& s) { s.clear_size_spans(); }},
      {"size_spans[1]", "1.2", [](Study& s) { s.set_size_spans(1, 1.2); }},
      {"size_spans[2]", "0.96", [](Study& s) { s.set_size_spans(2, 0.96); }},
      {"size_spans[0]", "-0.1", [](Study& s) { s.set_size_spans(0, -0.1); }},
      {"size_spans[1]", "nan", [](Study& s) { s.set_size_spans(1, kNan); }},
      {"size_spans[1]", "inf", [](Study& s) { s.set_size_spans(1, kInf); }},
      {"size_spans[2]", "0.5", [](Study& s) { s.set_size_spans(2, 0.5); }},  // repeats [1]
      {"lambda_min", "0.5", [](Study& s) { s.set_lambda_min(0.5); }},
      {"lambda_min", "nan", [](Study& s) { s.set_lambda_min(kNan); }},
      {"lambda_min", "-inf", [](Study& s) { s.set_lambda_min(-kInf); }},
      {"lambda_min", "12", [](Study& s) { s.set_lambda_min(12.0); }},
      {"lambda_max", "1.4", [](Study& s) { s.set_lambda_max(1.4); }},  // < lambda_min 1.5
      {"lambda_max", "10.5", [](Study& s) { s.set_lambda_max(10.5); }},
      {"lambda_max", "inf", [](Study& s) { s.set_lambda_max(kInf); }},
      {"lambda_max", "nan", [](Study& s) { s.set_lambda_max(kNan); }},
      {"lambda_max", "5",  // the default 5 is below a given lambda_min 6
       [](Study& s) {
         s.set_lambda_min(6.0);
         s.clear_lambda_max();
       }},
      {"psd", "1 point",
       [](Study& s) {
         set_psd(s, {{0, 0}});
       }},
      {"psd[0].passing", "0.1",
       [](Study& s) {
         set_psd(s, {{0, 0.1}, {1, 1}});
       }},
      {"psd[0].u", "0.2",
       [](Study& s) {
         set_psd(s, {{0.2, 0}, {1, 1}});
       }},
      {"psd[2].u", "0.5",
       [](Study& s) {
         set_psd(s, {{0, 0}, {0.5, 0.5}, {0.5, 0.6}, {1, 1}});
       }},
      {"psd[2].passing", "0.4",
       [](Study& s) {
         set_psd(s, {{0, 0}, {0.5, 0.5}, {0.7, 0.4}, {1, 1}});
       }},
      {"psd[2].passing", "0.9",
       [](Study& s) {
         set_psd(s, {{0, 0}, {0.5, 0.5}, {1, 0.9}});
       }},
      {"psd[1].u", "1.5",
       [](Study& s) {
         set_psd(s, {{0, 0}, {1.5, 1}});
       }},
      {"psd[1].passing", "none",
       [](Study& s) {
         set_psd(s, {{0, 0}, {1, 1}});
         s.mutable_psd(1)->clear_passing();
       }},
      {"custom_lambda", "1 point", [](Study& s) { s.add_custom_lambda()->set_lambda(2.0); }},
      {"custom_lambda", "none", [](Study& s) { set_custom(s, {}); }},
      {"custom_lambda[1].u", "1.5",
       [](Study& s) {
         set_custom(s, {{0, 1}, {1.5, 2}});
       }},
      {"custom_lambda[0].u", "-0.1",
       [](Study& s) {
         set_custom(s, {{-0.1, 1}, {1, 2}});
       }},
      {"custom_lambda[0].u", "nan",
       [](Study& s) {
         set_custom(s, {{kNan, 1}});
       }},
      {"custom_lambda[2].u", "0.5",
       [](Study& s) {
         set_custom(s, {{0, 1}, {0.5, 2}, {0.5, 3}});
       }},
      {"custom_lambda[1].u", "0.2",
       [](Study& s) {
         set_custom(s, {{0.5, 1}, {0.2, 2}});
       }},
      {"custom_lambda[0].lambda", "0.5",
       [](Study& s) {
         set_custom(s, {{0, 0.5}});
       }},
      {"custom_lambda[1].u", "none",
       [](Study& s) {
         set_custom(s, {{0, 1}, {1, 2}});
         s.mutable_custom_lambda(1)->clear_u();
       }},
      {"custom_lambda[0].lambda", "none",
       [](Study& s) {
         set_custom(s, {{0, 1}, {1, 2}});
         s.mutable_custom_lambda(0)->clear_lambda();
       }},
      {"custom_lambda[1].lambda", "11",
       [](Study& s) {
         set_custom(s, {{0, 1}, {1, 11}});
       }},
      {"custom_lambda[1].lambda", "inf",
       [](Study& s) {
         set_custom(s, {{0, 1}, {1, kInf}});
       }},
      {"particles", "49", [](Study& s) { s.set_particles(49); }},
      {"particles", "200001", [](Study& s) { s.set_particles(200001); }},
      {"particles", "-5", [](Study& s) { s.set_particles(-5); }},
      {"friction", "-0.1", [](Study& s) { s.set_friction(-0.1); }},
      {"friction", "nan", [](Study& s) { s.set_friction(kNan); }},
      {"friction", "11", [](Study& s) { s.set_friction(11.0); }},
      {"wall_friction", "-0.1", [](Study& s) { s.set_wall_friction(-0.1); }},
      {"wall_friction", "nan", [](Study& s) { s.set_wall_friction(kNan); }},
      {"wall_friction", "inf", [](Study& s) { s.set_wall_friction(kInf); }},
      {"inertial_number", "0", [](Study& s) { s.set_inertial_number(0.0); }},
      {"inertial_number", "-0.001", [](Study& s) { s.set_inertial_number(-1e-3); }},
      {"inertial_number", "1.5", [](Study& s) { s.set_inertial_number(1.5); }},
      {"inertial_number", "nan", [](Study& s) { s.set_inertial_number(kNan); }},
      {"pressure", "0", [](Study& s) { s.set_pressure(0.0); }},
      {"pressure", "-1", [](Study& s) { s.set_pressure(-1.0); }},
      {"pressure", "inf", [](Study& s) { s.set_pressure(kInf); }},
      {"pressure", "nan", [](Study& s) { s.set_pressure(kNan); }},
      {"target_strain", "0", [](Study& s) { s.set_target_strain(0.0); }},
      {"target_strain", "101", [](Study& s) { s.set_target_strain(101.0); }},
      {"target_strain", "nan", [](Study& s) { s.set_target_strain(kNan); }},
      {"seeds[2]", "7", [](Study& s) { s.add_seeds(7); }},
      {"seeds", "100001 runs",
       [](Study& s) {
         s.clear_size_spans();
         s.add_size_spans(0.5);
         s.clear_seeds();
         for (std::uint64_t i = 0; i <= kMaxRunsPerStudy; ++i)
           s.add_seeds(i);
       }},
      {"solver.time_step", "0", [](Study& s) { s.mutable_solver()->set_time_step(0.0); }},
      {"solver.time_step", "-0.001", [](Study& s) { s.mutable_solver()->set_time_step(-1e-3); }},
      {"solver.time_step", "nan", [](Study& s) { s.mutable_solver()->set_time_step(kNan); }},
      {"solver.time_step", "2", [](Study& s) { s.mutable_solver()->set_time_step(2.0); }},
      {"solver.tolerance", "0", [](Study& s) { s.mutable_solver()->set_tolerance(0.0); }},
      {"solver.tolerance", "1", [](Study& s) { s.mutable_solver()->set_tolerance(1.0); }},
      {"solver.tolerance", "nan", [](Study& s) { s.mutable_solver()->set_tolerance(kNan); }},
      {"solver.max_iterations", "0", [](Study& s) { s.mutable_solver()->set_max_iterations(0); }},
      {"solver.max_iterations", "10000001",
       [](Study& s) { s.mutable_solver()->set_max_iterations(10000001); }},
      {"solver.theta", "0.49", [](Study& s) { s.mutable_solver()->set_theta(0.49); }},
      {"solver.theta", "1.01", [](Study& s) { s.mutable_solver()->set_theta(1.01); }},
      {"solver.theta", "nan", [](Study& s) { s.mutable_solver()->set_theta(kNan); }},
      {"output.output_every_strain", "0",
       [](Study& s) { s.mutable_output()->set_output_every_strain(0.0); }},
      {"output.output_every_strain", "3.5",  // > target_strain 3
       [](Study& s) { s.mutable_output()->set_output_every_strain(3.5); }},
      {"output.output_every_strain", "nan",
       [](Study& s) { s.mutable_output()->set_output_every_strain(kNan); }},
      {"output.output_every_strain", "0.01",  // the default, > a given target_strain
       [](Study& s) {
         s.set_target_strain(0.005);
         s.mutable_output()->clear_output_every_strain();
       }},
      {"output.checkpoint_every_strain", "0",
       [](Study& s) { s.mutable_output()->set_checkpoint_every_strain(0.0); }},
      {"output.checkpoint_every_strain", "-1",
       [](Study& s) { s.mutable_output()->set_checkpoint_every_strain(-1.0); }},
      {"output.checkpoint_every_strain", "inf",
       [](Study& s) { s.mutable_output()->set_checkpoint_every_strain(kInf); }},
      {"name", "257 bytes", [](Study& s) { s.set_name(std::string(kMaxNameBytes + 1, 'x')); }},
      {"description", "65537 bytes",
       [](Study& s) { s.set_description(std::string(kMaxDescriptionBytes + 1, 'x')); }},
  };
  const Study good = parse_study_json(kFullCamel);
  ASSERT_NO_THROW(validate_study(good));
  for (const auto& bad : table) {
    SCOPED_TRACE(bad.field + " = " + bad.got);
    Study s = good;
    bad.spoil(s);
    const StudyError e = refusal([&] { validate_study(s); });
    EXPECT_EQ(e.field, bad.field) << e.what();
    const std::string message = e.what();
    EXPECT_EQ(message.rfind(bad.field, 0), 0u) << message;  // starts with the field
    EXPECT_NE(message.find("(got " + bad.got + ")"), std::string::npos) << message;
    // expand_runs validates first.
    EXPECT_EQ(refusal([&] { expand_runs(s); }).field, bad.field);
  }
}

TEST(StudyValidation, MessageShape) {
  Study s = parse_study_json(kFullCamel);
  s.set_size_spans(1, 1.2);
  const StudyError e = refusal([&] { validate_study(s); });
  EXPECT_STREQ(e.what(), "size_spans[1] must be in [0, 0.95] (got 1.2)");
}

TEST(StudyValidation, FirstBadFieldIsNamed) {
  Study s = parse_study_json(kFullCamel);
  s.mutable_solver()->set_theta(2.0);
  s.set_particles(10);
  EXPECT_EQ(refusal([&] { validate_study(s); }).field, "particles");
  s.set_size_spans(0, kNan);
  EXPECT_EQ(refusal([&] { validate_study(s); }).field, "size_spans[0]");
}

TEST(StudyValidation, NanAndInfinityFromJsonRefused) {
  const std::vector<std::pair<std::string, std::string>> table = {
      {R"({"case":"A","sizeSpans":["NaN"]})", "size_spans[0]"},
      {R"({"case":"A","sizeSpans":[0.5],"pressure":"Infinity"})", "pressure"},
      {R"({"case":"A","sizeSpans":[0.5],"friction":"-Infinity"})", "friction"},
      {R"({"case":"A","sizeSpans":[0.5],"solver":{"timeStep":"NaN"}})", "solver.time_step"},
      {R"({"case":"A","sizeSpans":[0.5],"output":{"checkpointEveryStrain":"Infinity"}})",
       "output.checkpoint_every_strain"},
      {R"({"case":3,"sizeSpans":[0.5],"customLambda":[{"u":"NaN","lambda":2}]})",
       "custom_lambda[0].u"},
      {R"({"case":9,"sizeSpans":[0.5]})", "case"},
      {R"({"case":"CUSTOM","sizeSpans":[0.5],"customLambda":[{"lambda":2}]})",
       "custom_lambda[0].u"},
      {R"({"case":"CUSTOM","sizeSpans":[0.5],"customLambda":[{"u":0,"lambda":2},{"u":1}]})",
       "custom_lambda[1].lambda"},
      {R"({"sizeSpans":[0.5]})", "case"},
      {R"({"case":"A"})", "size_spans"},
      {R"({"case":"A","sizeSpans":[]})", "size_spans"},
  };
  for (const auto& [json, field] : table) {
    SCOPED_TRACE(json);
    const Study s = parse_study_json(json);
    EXPECT_EQ(refusal([&] { validate_study(s); }).field, field);
  }
}

// ---------------------------------------------------------------------------------------------
// Expansion

TEST(StudyRuns, OrderAndCount) {
  const std::vector<RunParams> runs = expand_runs(parse_study_json(kFullCamel));
  ASSERT_EQ(runs.size(), 6u);
  const std::vector<std::pair<double, std::uint64_t>> expected = {{0.0, 7}, {0.0, 8}, {0.5, 7},
                                                                  {0.5, 8}, {0.9, 7}, {0.9, 8}};
  for (std::size_t i = 0; i < runs.size(); ++i) {
    SCOPED_TRACE(i);
    EXPECT_EQ(runs[i].size_span, expected[i].first);
    EXPECT_EQ(runs[i].seed, expected[i].second);
    EXPECT_EQ(runs[i].shape_case, ShapeCase::A);
    EXPECT_EQ(runs[i].lambda_min, 1.5);
    EXPECT_EQ(runs[i].lambda_max, 4.0);
    EXPECT_TRUE(runs[i].custom_lambda.empty());
    EXPECT_EQ(runs[i].particles, 2000);
    EXPECT_EQ(runs[i].friction, 0.5);
    EXPECT_EQ(runs[i].wall_friction, 0.3);
    EXPECT_EQ(runs[i].inertial_number, 0.002);
    EXPECT_EQ(runs[i].pressure, 2.0);
    EXPECT_EQ(runs[i].target_strain, 3.0);
    EXPECT_EQ(runs[i].time_step, 0.001);
    EXPECT_EQ(runs[i].tolerance, 0.0001);
    EXPECT_EQ(runs[i].max_iterations, 5000);
    EXPECT_EQ(runs[i].theta, 0.6);
    EXPECT_EQ(runs[i].output_every_strain, 0.02);
    EXPECT_EQ(runs[i].checkpoint_every_strain, 0.2);
  }
  // Seeds keep the order given.
  const auto reversed =
      expand_runs(parse_study_json(R"({"case":"A","sizeSpans":[0.2,0.1],"seeds":[3,1,2]})"));
  ASSERT_EQ(reversed.size(), 6u);
  EXPECT_EQ(reversed[0].size_span, 0.2);
  EXPECT_EQ(reversed[0].seed, 3u);
  EXPECT_EQ(reversed[2].seed, 2u);
  EXPECT_EQ(reversed[3].size_span, 0.1);
  EXPECT_EQ(reversed[3].seed, 3u);
}

TEST(StudyRuns, CustomTableAndCases) {
  const auto runs = expand_runs(parse_study_json(kCustom));
  ASSERT_EQ(runs.size(), 1u);
  EXPECT_EQ(runs[0].shape_case, ShapeCase::Custom);
  const std::vector<std::pair<double, double>> table = {{0.0, 3.0}, {0.5, 1.0}, {1.0, 5.0}};
  EXPECT_EQ(runs[0].custom_lambda, table);
  EXPECT_EQ(expand_runs(parse_study_json(kMinimal))[0].shape_case, ShapeCase::B);
}

// ---------------------------------------------------------------------------------------------
// Canonical run hash

TEST(RunHash, Sha256KnownVectors) {
  EXPECT_EQ(sha256_hex(""), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  EXPECT_EQ(sha256_hex("abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  EXPECT_EQ(sha256_hex("abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq"),
            "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1");
  EXPECT_EQ(sha256_hex(std::string(1000000, 'a')),
            "cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0");
  // Padding boundaries: 55, 63, 64, 65, 119 and 120 bytes.
  const std::vector<std::pair<std::size_t, std::string>> sizes = {
      {55, "d5e285683cd4efc02d021a5c62014694958901005d6f71e89e0989fac77e4072"},
      {63, "75220b47218278e656f2013bb8f0c455a25eaf01e86c64924e9d48d89776d6f2"},
      {64, "7ce100971f64e7001e8fe5a51973ecdfe1ced42befe7ee8d5fd6219506b5393c"},
      {65, "9537c5fdf120482f7d58d25e9ed583f52c02b4e304ea814db1633ad565aed7e9"},
      {119, "000b48d4edf0fa7bee3c6236ecd2785baa5db4eeb8bb54341b029e0d9fa5fb0c"},
      {120, "13f05a0b594787f5ecd315edc96141bd3243203d1b7d4f0836f37308b276ba98"},
  };
  for (const auto& [n, digest] : sizes)
    EXPECT_EQ(sha256_hex(std::string(n, 'x')), digest) << n;
}

TEST(RunHash, CanonicalTextFormat) {
  RunParams r;
  r.custom_lambda = {{0.0, 1.0}, {0.25, 2.5}};
  r.size_span = 0.1;
  EXPECT_EQ(canonical_run_text(r),
            "granular-run/2\n"
            "shape_case=A\n"
            "size_span=0.1\n"
            "lambda_min=1\n"
            "lambda_max=5\n"
            "custom_lambda=0:1,0.25:2.5\n"
            "particles=1000\n"
            "seed=1\n"
            "friction=0.4\n"
            "wall_friction=0.4\n"
            "inertial_number=0.001\n"
            "pressure=1\n"
            "target_strain=4\n"
            "time_step=0.002\n"
            "tolerance=0.0001666\n"
            "max_iterations=10000\n"
            "theta=0.5\n"
            "solver_method=anderson\n"
            "output_every_strain=0.01\n"
            "checkpoint_every_strain=0.1\n");
  const std::string hash = canonical_run_hash(r);
  EXPECT_EQ(hash, sha256_hex(canonical_run_text(r)));
  ASSERT_EQ(hash.size(), 64u);
  EXPECT_EQ(hash.find_first_not_of("0123456789abcdef"), std::string::npos);
}

TEST(RunHash, StableAcrossFormattingOfEqualJson) {
  const auto a = expand_runs(parse_study_json(kFullCamel));
  const auto b = expand_runs(parse_study_json(kFullSnake));
  ASSERT_EQ(a.size(), b.size());
  std::set<std::string> distinct;
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(canonical_run_hash(a[i]), canonical_run_hash(b[i])) << i;
    EXPECT_EQ(canonical_run_hash(a[i]), canonical_run_hash(a[i])) << i;
    distinct.insert(canonical_run_hash(a[i]));
  }
  EXPECT_EQ(distinct.size(), a.size());  // the runs of one study all differ
  // Explicit defaults hash as omitted ones.
  const auto omitted = expand_runs(parse_study_json(kMinimal));
  const auto explicit_defaults = expand_runs(parse_study_json(R"({
      "case": "B", "size_spans": [0.30], "lambda_min": 1, "lambda_max": 5, "particles": 1000,
      "friction": 0.4, "wall_friction": 0.4, "inertial_number": 1e-3, "pressure": 1,
      "target_strain": 4, "seeds": [1],
      "solver": {"time_step": 0.002, "tolerance": 1.666e-4, "max_iterations": 10000, "theta": 0.5},
      "output": {"output_every_strain": 0.01, "checkpoint_every_strain": 0.1}})"));
  EXPECT_EQ(canonical_run_hash(omitted[0]), canonical_run_hash(explicit_defaults[0]));
}

TEST(RunHash, SameRunOfDifferentStudiesSameHash) {
  const auto first = expand_runs(parse_study_json(
      R"({"name":"one","case":"A","sizeSpans":[0.2,0.5],"seeds":[1,2],"particles":500})"));
  const auto second = expand_runs(parse_study_json(
      R"({"name":"two","description":"other","case":"A","sizeSpans":[0.5],"seeds":[2],"particles":500})"));
  ASSERT_EQ(first.size(), 4u);
  ASSERT_EQ(second.size(), 1u);
  EXPECT_EQ(canonical_run_hash(first[3]), canonical_run_hash(second[0]));
  EXPECT_NE(canonical_run_hash(first[2]), canonical_run_hash(second[0]));
}

// At S = 0 both cases draw one sample (protocol/sample.hpp), so a case-B study's S = 0 run is
// case A's run, with its hash, and is computed once; at S > 0 the cases stay apart.
TEST(RunHash, CaseBAtZeroSizeSpanIsTheCaseARun) {
  const auto b = expand_runs(parse_study_json(R"({"case":"B","sizeSpans":[0,0.5],"seeds":[4]})"));
  const auto a = expand_runs(parse_study_json(R"({"case":"A","sizeSpans":[0,0.5],"seeds":[4]})"));
  ASSERT_EQ(b.size(), 2u);
  ASSERT_EQ(a.size(), 2u);
  EXPECT_EQ(b[0].shape_case, ShapeCase::A);
  EXPECT_EQ(canonical_run_hash(b[0]), canonical_run_hash(a[0]));
  EXPECT_EQ(b[1].shape_case, ShapeCase::B);
  EXPECT_NE(canonical_run_hash(b[1]), canonical_run_hash(a[1]));
  // -0 is the span 0: the same run, named without a sign.
  const auto negative =
      expand_runs(parse_study_json(R"({"case":"B","sizeSpans":[-0.0],"seeds":[4]})"));
  EXPECT_EQ(canonical_run_hash(negative[0]), canonical_run_hash(a[0]));
  EXPECT_FALSE(std::signbit(negative[0].size_span));
  EXPECT_EQ(run_name(negative[0]), run_name(a[0]));
  // Only case B is folded: a custom table keeps its own hash, even one that draws case A's
  // shapes (tables are not compared with the cases).
  const auto custom = expand_runs(parse_study_json(
      R"({"case":"CUSTOM","sizeSpans":[0],"seeds":[4],"customLambda":[{"u":0,"lambda":1},{"u":1,"lambda":5}]})"));
  EXPECT_EQ(custom[0].shape_case, ShapeCase::Custom);
  EXPECT_NE(canonical_run_hash(custom[0]), canonical_run_hash(a[0]));
}

TEST(RunHash, EveryFieldChangesIt) {
  const RunParams base = [] {
    RunParams r;
    r.custom_lambda = {{0.0, 1.0}, {1.0, 5.0}};
    return r;
  }();
  const std::vector<std::pair<std::string, std::function<void(RunParams&)>>> changes = {
      {"shape_case B", [](RunParams& r) { r.shape_case = ShapeCase::B; }},
      {"shape_case Custom", [](RunParams& r) { r.shape_case = ShapeCase::Custom; }},
      {"size_span", [](RunParams& r) { r.size_span = 0.5; }},
      {"size_span by one ulp", [](RunParams& r) { r.size_span = 5e-324; }},
      {"lambda_min", [](RunParams& r) { r.lambda_min = 1.5; }},
      {"lambda_max", [](RunParams& r) { r.lambda_max = 4.0; }},
      {"custom_lambda u", [](RunParams& r) { r.custom_lambda[0].first = 0.1; }},
      {"custom_lambda lambda", [](RunParams& r) { r.custom_lambda[1].second = 4.0; }},
      {"custom_lambda extra point", [](RunParams& r) { r.custom_lambda.emplace_back(1.0, 5.0); }},
      {"custom_lambda empty", [](RunParams& r) { r.custom_lambda.clear(); }},
      {"psd",
       [](RunParams& r) {
         r.psd = {{0.0, 0.0}, {0.5, 0.7}, {1.0, 1.0}};
       }},
      {"psd passing",
       [](RunParams& r) {
         r.psd = {{0.0, 0.0}, {0.5, 0.6}, {1.0, 1.0}};
       }},
      {"particles", [](RunParams& r) { r.particles = 1001; }},
      {"seed", [](RunParams& r) { r.seed = 2; }},
      {"friction", [](RunParams& r) { r.friction = 0.3; }},
      {"wall_friction", [](RunParams& r) { r.wall_friction = 0.3; }},
      {"inertial_number", [](RunParams& r) { r.inertial_number = 1e-4; }},
      {"pressure", [](RunParams& r) { r.pressure = 2.0; }},
      {"target_strain", [](RunParams& r) { r.target_strain = 3.0; }},
      {"time_step", [](RunParams& r) { r.time_step = 1e-3; }},
      {"tolerance", [](RunParams& r) { r.tolerance = 1e-4; }},
      {"max_iterations", [](RunParams& r) { r.max_iterations = 9999; }},
      {"theta", [](RunParams& r) { r.theta = 0.6; }},
      {"output_every_strain", [](RunParams& r) { r.output_every_strain = 0.02; }},
      {"checkpoint_every_strain", [](RunParams& r) { r.checkpoint_every_strain = 0.2; }},
  };
  std::set<std::string> hashes = {canonical_run_hash(base)};
  for (const auto& [what, change] : changes) {
    RunParams r = base;
    change(r);
    EXPECT_TRUE(hashes.insert(canonical_run_hash(r)).second) << what;
  }
  // -0 is the same size span as 0.
  RunParams negative_zero = base;
  negative_zero.size_span = -0.0;
  EXPECT_EQ(canonical_run_hash(negative_zero), canonical_run_hash(base));
}

TEST(RunHash, EveryStudyFieldChangesIt) {
  const std::string base = R"({"case":"A","sizeSpans":[0.5],"seeds":[1])";
  const std::string base_hash = canonical_run_hash(expand_runs(parse_study_json(base + "}"))[0]);
  const std::vector<std::string> changes = {
      R"(,"lambdaMin":1.1)",
      R"(,"lambdaMax":4.9)",
      R"(,"particles":999)",
      R"(,"friction":0.41)",
      R"(,"wallFriction":0.39)",
      R"(,"inertialNumber":0.0011)",
      R"(,"pressure":1.01)",
      R"(,"targetStrain":3.9)",
      R"(,"solver":{"timeStep":0.0021})",
      R"(,"solver":{"tolerance":0.0001})",
      R"(,"solver":{"maxIterations":10001})",
      R"(,"solver":{"theta":0.55})",
      R"(,"output":{"outputEveryStrain":0.011})",
      R"(,"output":{"checkpointEveryStrain":0.11})",
  };
  std::set<std::string> hashes = {base_hash};
  for (const auto& change : changes) {
    SCOPED_TRACE(change);
    const auto runs = expand_runs(parse_study_json(base + change + "}"));
    ASSERT_EQ(runs.size(), 1u);
    EXPECT_TRUE(hashes.insert(canonical_run_hash(runs[0])).second);
  }
  // case, size span and seed, and a custom table.
  const auto case_b = expand_runs(parse_study_json(R"({"case":"B","sizeSpans":[0.5]})"));
  EXPECT_TRUE(hashes.insert(canonical_run_hash(case_b[0])).second);
  const auto other_span = expand_runs(parse_study_json(R"({"case":"A","sizeSpans":[0.51]})"));
  const auto other_seed =
      expand_runs(parse_study_json(R"({"case":"A","sizeSpans":[0.5],"seeds":[2]})"));
  EXPECT_TRUE(hashes.insert(canonical_run_hash(other_span[0])).second);
  EXPECT_TRUE(hashes.insert(canonical_run_hash(other_seed[0])).second);
  const auto custom = expand_runs(parse_study_json(
      R"({"case":"CUSTOM","sizeSpans":[0.5],"customLambda":[{"u":0,"lambda":1},{"u":1,"lambda":5}]})"));
  const auto custom2 = expand_runs(parse_study_json(
      R"({"case":"CUSTOM","sizeSpans":[0.5],"customLambda":[{"u":0,"lambda":1},{"u":1,"lambda":4}]})"));
  EXPECT_TRUE(hashes.insert(canonical_run_hash(custom[0])).second);
  EXPECT_TRUE(hashes.insert(canonical_run_hash(custom2[0])).second);
  // Name and description are not part of a run.
  EXPECT_EQ(canonical_run_hash(
                expand_runs(parse_study_json(base + R"(,"name":"x","description":"y"})"))[0]),
            base_hash);
}

}  // namespace
}  // namespace granular

namespace granular {
namespace {

using granular::v1::Study;

// The message of the StudyError validate_study throws for `s`, or "" when it accepts it.
std::string refusal(const Study& s, std::string* field = nullptr) {
  try {
    validate_study(s);
  } catch (const StudyError& e) {
    if (field) *field = e.field;
    return e.what();
  }
  return "";
}

TEST(StudyValidation, TooFewGrainsForTheSizeSpanAreRefusedNamingTheCountThatWorks) {
  // Case A at S = 0.6 with lambda up to 5: the longest grain is 1.6 x 5 = 8 mean sizes, so a
  // cell 2.5 of them wide and high (20 x 20 at solid fraction 0.8) needs 320 / <A> grains.
  Study s = parse_study_json(
      R"({"case": "A", "sizeSpans": [0, 0.3, 0.6], "lambdaMax": 5, "particles": 100})");
  std::string field;
  const std::string message = refusal(s, &field);
  EXPECT_EQ(field, "particles");
  EXPECT_NE(message.find("at least 334 for size_spans[2] = 0.6 (case A, lambda 1 to 5)"),
            std::string::npos)
      << message;
  EXPECT_NE(message.find("longest grain is 8 mean sizes"), std::string::npos) << message;
  EXPECT_NE(message.find("(got 100)"), std::string::npos) << message;
  s.set_particles(333);
  EXPECT_NE(refusal(s), "");
  s.set_particles(334);
  EXPECT_EQ(refusal(s), "");
  // Case B puts its longest grains (lambda 5) at the small end: 100 grains are enough.
  s.set_case_(Study::B);
  s.set_particles(100);
  EXPECT_EQ(refusal(s), "");
  // Every other field is checked first: a bad friction is named before the count.
  s.set_case_(Study::A);
  s.set_friction(-1.0);
  refusal(s, &field);
  EXPECT_EQ(field, "friction");
}

TEST(StudyValidation, TheCustomTableSetsTheLongestGrain) {
  // Elongated grains in the middle of the size range only: lambda 8 at u = 0.5 (d = 1 at
  // S = 0.5), so the longest grain is 8 long wherever the ends are.
  Study s = parse_study_json(R"({"case": "CUSTOM", "sizeSpans": [0.5], "particles": 60,
      "customLambda": [{"u": 0, "lambda": 1}, {"u": 0.5, "lambda": 8}, {"u": 1, "lambda": 1}]})");
  std::string field;
  const std::string message = refusal(s, &field);
  EXPECT_EQ(field, "particles");
  EXPECT_NE(message.find("longest grain is 8 mean sizes"), std::string::npos) << message;
  EXPECT_NE(message.find("(case CUSTOM)"), std::string::npos) << message;
}

}  // namespace
}  // namespace granular

namespace granular {
namespace {

TEST(StudyValidation, SolverMethodIsNlgsOrAnderson) {
  Study s = parse_study_json(R"({"case": "B", "sizeSpans": [0.3], "solver": {"method": "nlgs"}})");
  const auto runs = expand_runs(s);
  ASSERT_EQ(runs.size(), 1u);
  EXPECT_EQ(runs[0].solver_method, ContactSolver::Nlgs);
  EXPECT_NE(canonical_run_text(runs[0]).find("solver_method=nlgs\n"), std::string::npos);
  EXPECT_EQ(parse_canonical_run_text(canonical_run_text(runs[0])).solver_method,
            ContactSolver::Nlgs);
  s.mutable_solver()->set_method("fast");
  try {
    validate_study(s);
    ADD_FAILURE() << "solver.method \"fast\" accepted";
  } catch (const StudyError& e) {
    EXPECT_EQ(e.field, "solver.method");
    EXPECT_NE(std::string(e.what()).find("\"nlgs\" or \"anderson\""), std::string::npos)
        << e.what();
  }
  // Unset: the Anderson-accelerated solve.
  EXPECT_EQ(expand_runs(parse_study_json(R"({"case": "B", "sizeSpans": [0.3]})"))[0].solver_method,
            ContactSolver::Anderson);
}

}  // namespace
}  // namespace granular

namespace granular {
namespace {

std::size_t peak_rss_kb() {
  std::ifstream status("/proc/self/status");
  std::string line;
  while (std::getline(status, line))
    if (line.starts_with("VmHWM:")) return std::stoul(line.substr(6));
  return 0;
}

// Text beyond the bounds is refused before any parser runs, naming the bound, and the memory
// a deep text takes stays small (a path per nesting level once took 24 GB at depth 400 000).
TEST(StudyJson, TextBeyondTheBoundsIsRefusedNamingTheBound) {
  auto nested = [](std::size_t depth) {
    std::string text = R"({"case":"A","sizeSpans":)";
    text.append(depth, '[');
    text.append(depth, ']');
    text += "}";
    return text;
  };
  const std::size_t before = peak_rss_kb();
  StudyError e = refusal([&] { parse_study_json(nested(400000)); });
  EXPECT_EQ(e.field, "");
  EXPECT_NE(std::string(e.what()).find("nested deeper than the limit of 32 levels"),
            std::string::npos)
      << e.what();
  EXPECT_LT(peak_rss_kb(), before + 64 * 1024) << "peak memory grew by more than 64 MB";
  // At the bound the text reaches the parsers (and is refused for what it is).
  e = refusal([&] { parse_study_json(nested(kMaxStudyJsonDepth - 1)); });
  EXPECT_EQ(std::string(e.what()).find("limit"), std::string::npos) << e.what();
  // Brackets inside strings do not count.
  const Study named = parse_study_json(R"({"case":"A","sizeSpans":[0.1],"name":")" +
                                       std::string(100, '[') + R"("})");
  EXPECT_EQ(named.name(), std::string(100, '['));

  std::string big = R"({"case":"A","sizeSpans":[0.1],"description":")";
  big.append(kMaxStudyJsonBytes, 'x');
  big += "\"}";
  e = refusal([&] { parse_study_json(big); });
  EXPECT_NE(std::string(e.what()).find("more than the limit of 4194304"), std::string::npos)
      << e.what();

  // A single-quoted string (protobuf takes one) must not hide the rest from the scan.
  std::string hidden = R"({"name":'"',"sizeSpans":[0)";
  for (std::size_t i = 0; i < 2 * kMaxStudyJsonListEntries; ++i)
    hidden += ",0";
  hidden += "]}";
  e = refusal([&] { parse_study_json(hidden); });
  EXPECT_NE(std::string(e.what()).find("a single quote at byte 8"), std::string::npos) << e.what();
  e = refusal([&] { parse_study_json(R"({"case":"A" /* " */,"sizeSpans":[[[[[[]]]]]]})"); });
  EXPECT_NE(std::string(e.what()).find("a comment at byte 12"), std::string::npos) << e.what();

  std::string list = R"({"case":"A","sizeSpans":[0)";
  for (std::size_t i = 0; i < kMaxStudyJsonListEntries; ++i)
    list += ",0";
  list += "]}";
  e = refusal([&] { parse_study_json(list); });
  EXPECT_NE(std::string(e.what()).find("a list of more than 100000 entries"), std::string::npos)
      << e.what();
}

// No field is a list of lists: protobuf's parser flattened one ([[]] read as no size spans).
TEST(StudyJson, AListInsideAListIsRefused) {
  for (const char* json :
       {R"({"case":"A","sizeSpans":[[]]})", R"({"case":"A","sizeSpans":[[0.1]]})",
        R"({"case":"A","sizeSpans":[0.1,[0.2]]})", R"({"customLambda":[[{"u":0,"lambda":1}]]})"}) {
    SCOPED_TRACE(json);
    const StudyError e = refusal([&] { parse_study_json(json); });
    EXPECT_NE(std::string(e.what()).find("list inside a list"), std::string::npos) << e.what();
    EXPECT_NE(e.field.find("["), std::string::npos) << e.field;
  }
}

}  // namespace
}  // namespace granular

namespace granular {
namespace {

TEST(StudyJson, TextThatIsNotUtf8IsRefusedNamingTheByte) {
  EXPECT_EQ(first_invalid_utf8("plain ascii"), std::string_view::npos);
  EXPECT_EQ(first_invalid_utf8("\u03bd \u00b1 \U0001F600"), std::string_view::npos);
  const std::vector<std::pair<std::string, std::size_t>> bad = {
      {"ab\xff", 2},            // never in UTF-8
      {"a\xc0\xaf", 1},         // overlong "/"
      {"\xe0\x80\xaf", 0},      // overlong, three bytes
      {"x\xed\xa0\x80", 1},     // a surrogate, U+D800
      {"\xf4\x90\x80\x80", 0},  // above U+10FFFF
      {"ok \xce", 3},           // cut short
      {"\xce\x41", 0},          // continuation missing
  };
  for (const auto& [text, at] : bad) {
    EXPECT_EQ(first_invalid_utf8(text), at) << text;
  }
  const StudyError e =
      refusal([] { parse_study_json("{\"case\":\"A\",\"sizeSpans\":[0.1],\"name\":\"a\xff\"}"); });
  EXPECT_EQ(e.field, "");
  EXPECT_NE(std::string(e.what()).find("not UTF-8 at byte 39"), std::string::npos) << e.what();
}

}  // namespace
}  // namespace granular

namespace granular {
namespace {

// A custom grading goes into every run with S > 0 and into its hash; a run at S = 0 (one size)
// is the run without it, as is a study without a table (its texts unchanged by the field).
TEST(StudyRuns, CustomGradingReachesTheRunsAboveZeroSpan) {
  const std::string grading =
      R"(,"psd":[{"u":0,"passing":0},{"u":0.3,"passing":0.6},{"u":1,"passing":1}])";
  const std::string base = R"({"case":"A","sizeSpans":[0,0.5],"seeds":[2],"particles":400)";
  const auto with = expand_runs(parse_study_json(base + grading + "}"));
  const auto without = expand_runs(parse_study_json(base + "}"));
  ASSERT_EQ(with.size(), 2u);
  EXPECT_TRUE(with[0].psd.empty());
  EXPECT_EQ(canonical_run_hash(with[0]), canonical_run_hash(without[0]));
  ASSERT_EQ(with[1].psd.size(), 3u);
  EXPECT_EQ(with[1].psd[1], (std::pair{0.3, 0.6}));
  EXPECT_NE(canonical_run_hash(with[1]), canonical_run_hash(without[1]));
  EXPECT_NE(canonical_run_text(with[1]).find("\npsd=0:0,0.3:0.6,1:1\n"), std::string::npos)
      << canonical_run_text(with[1]);
  EXPECT_EQ(canonical_run_text(without[1]).find("psd="), std::string::npos);
  // The grading changes how many grains a span needs: with most of the area in the smallest
  // grains the mean grain is smaller, so a cell as many longest grains wide takes more of them.
  RunParams uniform;
  uniform.size_span = 0.9;
  RunParams fines = uniform;
  fines.psd = {{0.0, 0.0}, {0.1, 0.8}, {1.0, 1.0}};
  const int enough = sample_scale(uniform).min_particles;
  EXPECT_GT(sample_scale(fines).min_particles, enough);
  const std::string study =
      R"({"case":"A","sizeSpans":[0.9],"particles":)" + std::to_string(enough);
  EXPECT_NO_THROW(validate_study(parse_study_json(study + "}")));
  try {
    validate_study(parse_study_json(
        study + R"(,"psd":[{"u":0,"passing":0},{"u":0.1,"passing":0.8},{"u":1,"passing":1}]})"));
    ADD_FAILURE() << "too few grains for the grading accepted";
  } catch (const StudyError& e) {
    EXPECT_EQ(e.field, "particles") << e.what();
  }
}

}  // namespace
}  // namespace granular
