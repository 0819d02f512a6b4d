// The NIST StRD nonlinear regression problems (tests/data/nist), solved by
// plain ceres::Solve and by the drop-in ceres_asker::Solve with the options
// Ceres' own nist example uses for Levenberg-Marquardt. None of these
// problems has a loss function, so the drop-in must behave like plain Ceres:
// the same termination type, the same final cost (1e-9 relative), and a
// solution (LRE >= 4, as in Ceres' example) wherever plain Ceres finds one.

#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <limits>
#include <map>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "ceres/ceres.h"
#include "ceres_asker/solve.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "scoped_temp_dir.h"
#include "nist_problems.h"

namespace ceres_asker_tests {
namespace {

using ::testing::HasSubstr;

const char kDataDir[] = CERES_ASKER_NIST_DATA_DIR;

std::string DataFile(const std::string& name) {
  return std::string(kDataDir) + "/" + name + ".dat";
}

// The options of Ceres' examples/nist.cc by default: trust region,
// Levenberg-Marquardt, DENSE_QR (Eigen), 10000 iterations, initial trust
// region radius 1e4, monotonic steps, and all three tolerances at machine
// epsilon. Silent, single-threaded.
ceres::Solver::Options NistOptions() {
  ceres::Solver::Options o;
  o.minimizer_type = ceres::TRUST_REGION;
  o.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
  o.linear_solver_type = ceres::DENSE_QR;
  o.dense_linear_algebra_library_type = ceres::EIGEN;
  o.max_num_iterations = 10000;
  o.initial_trust_region_radius = 1e4;
  o.use_nonmonotonic_steps = false;
  o.function_tolerance = std::numeric_limits<double>::epsilon();
  o.gradient_tolerance = std::numeric_limits<double>::epsilon();
  o.parameter_tolerance = std::numeric_limits<double>::epsilon();
  o.num_threads = 1;
  o.logging_type = ceres::SILENT;
  o.minimizer_progress_to_stdout = false;
  return o;
}

enum class Which { kPlain, kDropIn };

void RunSolver(Which which, const ceres::Solver::Options& options,
               ceres::Problem* problem, ceres::Solver::Summary* summary) {
  if (which == Which::kPlain) {
    ceres::Solve(options, problem, summary);
  } else {
    ceres_asker::Solve(options, problem, summary);
  }
}

struct Outcome {
  std::vector<double> b;
  double cost = 0.0;          // ½ Σ r², evaluated at the final b
  double summary_cost = 0.0;  // what the summary says
  ceres::TerminationType termination = ceres::FAILURE;
  std::string message;
  int iterations = 0;
  double lre = 0.0;
  bool solved() const { return lre >= 4.0; }
};

const NistData& Data(const std::string& name) {
  static std::map<std::string, NistData> cache;
  auto it = cache.find(name);
  if (it == cache.end()) {
    it = cache.emplace(name, ReadNistFile(DataFile(name))).first;
  }
  return it->second;
}

Outcome Solve(const std::string& name, int start, Which which) {
  const NistData& data = Data(name);
  const NistModel* model = FindNistModel(name);
  Outcome out;
  out.b = data.start[start - 1];
  ceres::Problem problem;
  AddNistResiduals(data, *model, out.b.data(), &problem);
  ceres::Solver::Summary summary;
  RunSolver(which, NistOptions(), &problem, &summary);
  problem.Evaluate(ceres::Problem::EvaluateOptions(), &out.cost, nullptr,
                   nullptr, nullptr);
  out.summary_cost = summary.final_cost;
  out.termination = summary.termination_type;
  out.message = summary.message;
  out.iterations = static_cast<int>(summary.iterations.size());
  out.lre = LogRelativeError(out.b, data.certified);
  return out;
}

// Both solves of one case, computed once per process.
const std::pair<Outcome, Outcome>& Outcomes(const std::string& name,
                                            int start) {
  static std::map<std::pair<std::string, int>, std::pair<Outcome, Outcome>>
      cache;
  const auto key = std::make_pair(name, start);
  auto it = cache.find(key);
  if (it == cache.end()) {
    Outcome plain = Solve(name, start, Which::kPlain);
    Outcome drop_in = Solve(name, start, Which::kDropIn);
    it = cache.emplace(key, std::make_pair(plain, drop_in)).first;
  }
  return it->second;
}

// Within 1e-9 relative, or both below 1e-20; the same non-finite value
// (both +inf, both NaN) counts as agreeing.
bool CostsAgree(double a, double b) {
  if (std::isnan(a) || std::isnan(b)) return std::isnan(a) && std::isnan(b);
  if (!std::isfinite(a) || !std::isfinite(b)) return a == b;
  if (a < 1e-20 && b < 1e-20) return true;
  return std::fabs(a - b) <= 1e-9 * std::max(std::fabs(a), std::fabs(b));
}

std::string Term(ceres::TerminationType t) {
  return ceres::TerminationTypeToString(t);
}

std::string Row(const std::string& name, int start, const Outcome& plain,
                const Outcome& drop_in) {
  char buf[256];
  std::snprintf(buf, sizeof(buf),
                "NIST %-9s start %d | plain LRE %4.1f %-11s cost %.10e | "
                "drop-in LRE %4.1f %-11s cost %.10e",
                name.c_str(), start, plain.lre, Term(plain.termination).c_str(),
                plain.cost, drop_in.lre, Term(drop_in.termination).c_str(),
                drop_in.cost);
  return buf;
}

// ---------------------------------------------------------------------------
// The data and the models, before any solver.

TEST(NistData, AllFilesReadWithTheirStatedCounts) {
  ASSERT_EQ(NistModels().size(), 27u);
  int observations = 0;
  for (const NistModel& m : NistModels()) {
    SCOPED_TRACE(m.name);
    NistData d;
    ASSERT_NO_THROW(d = ReadNistFile(DataFile(m.name)));
    EXPECT_EQ(d.dataset_name, m.name);
    EXPECT_EQ(d.num_parameters, m.num_parameters);
    EXPECT_EQ(d.num_predictors, m.num_predictors);
    EXPECT_EQ(static_cast<int>(d.y.size()), d.num_observations);
    EXPECT_EQ(d.x.size(), d.y.size() * d.num_predictors);
    EXPECT_EQ(static_cast<int>(d.certified.size()), d.num_parameters);
    EXPECT_EQ(static_cast<int>(d.start[0].size()), d.num_parameters);
    EXPECT_EQ(static_cast<int>(d.start[1].size()), d.num_parameters);
    observations += d.num_observations;
  }
  std::cout << "NIST: 27 files, " << observations << " observations\n";
}

// A few numbers read back against the files' text (Misra1a's header and its
// first and last data lines, Bennett5's certified b1, Nelson's predictors).
TEST(NistData, SpotChecks) {
  const NistData& misra = Data("Misra1a");
  EXPECT_EQ(misra.num_observations, 14);
  EXPECT_EQ(misra.start[0], (std::vector<double>{500.0, 1e-4}));
  EXPECT_EQ(misra.start[1], (std::vector<double>{250.0, 5e-4}));
  EXPECT_EQ(misra.certified,
            (std::vector<double>{2.3894212918E+02, 5.5015643181E-04}));
  EXPECT_EQ(misra.certified_rss, 1.2455138894E-01);
  EXPECT_EQ(misra.y.front(), 10.07);
  EXPECT_EQ(misra.x.front(), 77.6);
  EXPECT_EQ(misra.y.back(), 81.78);
  EXPECT_EQ(misra.x.back(), 760.0);

  const NistData& bennett = Data("Bennett5");
  EXPECT_EQ(bennett.num_observations, 154);
  EXPECT_EQ(bennett.certified[0], -2.5235058043E+03);

  const NistData& nelson = Data("Nelson");
  EXPECT_EQ(nelson.num_observations, 128);
  EXPECT_EQ(nelson.num_predictors, 2);
  EXPECT_EQ(nelson.x[0], 1.0);
  EXPECT_EQ(nelson.x[1], 180.0);

  const NistData& thurber = Data("Thurber");
  EXPECT_EQ(thurber.num_observations, 37);
  EXPECT_EQ(thurber.certified[6], 4.9727297349E-02);
  const NistData& mgh09 = Data("MGH09");
  EXPECT_EQ(mgh09.num_observations, 11);
  EXPECT_EQ(mgh09.start[0][0], 25.0);
}

// The model at the certified values reproduces the certified residual sum of
// squares: this checks each model formula and each file's data together.
TEST(NistData, ModelsReproduceTheCertifiedResidualSumOfSquares) {
  for (const NistModel& m : NistModels()) {
    SCOPED_TRACE(m.name);
    const NistData& d = Data(m.name);
    std::vector<double> b = d.certified;
    ceres::Problem problem;
    AddNistResiduals(d, m, b.data(), &problem);
    double cost = 0.0;
    ASSERT_TRUE(problem.Evaluate(ceres::Problem::EvaluateOptions(), &cost,
                                 nullptr, nullptr, nullptr));
    // 1e-6 relative; and 1e-18 absolute for Lanczos1, whose data are
    // exact to 13 digits (certified RSS 1.4e-25) while the certified b are
    // rounded to 11.
    EXPECT_NEAR(2.0 * cost, d.certified_rss, 1e-6 * d.certified_rss + 1e-18)
        << m.name << ": RSS at the certified values";
  }
}

// ---------------------------------------------------------------------------
// The reader rejects malformed files, naming the file and the line.

class NistReaderTest : public ::testing::Test {
 protected:
  std::vector<std::string> Misra1aLines() {
    std::ifstream in(DataFile("Misra1a"));
    std::vector<std::string> lines;
    std::string line;
    while (std::getline(in, line)) lines.push_back(line);
    return lines;
  }

  std::string Write(const std::string& name,
                    const std::vector<std::string>& lines) {
    const std::string path =
        ceres_asker::testing_util::ProgramTempDir("nist_test").Sub("nist_reader_" + name + ".dat");
    std::ofstream out(path);
    for (const std::string& l : lines) out << l << "\n";
    return path;
  }

  // The error message for the file, or "" if it was read.
  std::string Error(const std::string& path) {
    try {
      ReadNistFile(path);
    } catch (const std::runtime_error& e) {
      return e.what();
    }
    return "";
  }
};

TEST_F(NistReaderTest, ReadsTheUnchangedCopy) {
  const std::string path = Write("unchanged", Misra1aLines());
  EXPECT_EQ(Error(path), "");
}

TEST_F(NistReaderTest, RejectsAMissingDataLine) {
  std::vector<std::string> lines = Misra1aLines();
  lines.pop_back();  // 13 data lines for 14 stated observations
  const std::string path = Write("short", lines);
  EXPECT_THAT(Error(path), HasSubstr(path + ":73: the file ends at line 73"));
}

TEST_F(NistReaderTest, RejectsABadNumber) {
  std::vector<std::string> lines = Misra1aLines();
  lines[64 - 1] = "      23.93E0     19O.8E0";  // letter O for zero
  const std::string path = Write("bad_number", lines);
  EXPECT_THAT(Error(path), HasSubstr(path + ":64: \"19O.8E0\" is not a "
                                            "number"));
}

TEST_F(NistReaderTest, RejectsAWrongNumberOfColumns) {
  std::vector<std::string> lines = Misra1aLines();
  lines[70 - 1] += "   1.0";
  const std::string path = Write("columns", lines);
  EXPECT_THAT(Error(path), HasSubstr(path + ":70: expected 2 numbers"));
}

TEST_F(NistReaderTest, RejectsObservationCountsThatDisagree) {
  std::vector<std::string> lines = Misra1aLines();
  ASSERT_THAT(lines[47 - 1], HasSubstr("Number of Observations:"));
  lines[47 - 1] = "Number of Observations:                            15";
  const std::string path = Write("count", lines);
  EXPECT_THAT(Error(path),
              HasSubstr(path + ":47: Number of Observations 15 differs"));
}

TEST_F(NistReaderTest, RejectsParametersOutOfOrder) {
  std::vector<std::string> lines = Misra1aLines();
  ASSERT_THAT(lines[42 - 1], HasSubstr("b2 ="));
  lines[42 - 1].replace(lines[42 - 1].find("b2"), 2, "b3");
  const std::string path = Write("order", lines);
  EXPECT_THAT(Error(path),
              HasSubstr(path + ":42: expected parameter b2, found b3"));
}

TEST_F(NistReaderTest, RejectsTextAfterTheData) {
  std::vector<std::string> lines = Misra1aLines();
  lines.push_back("      90.00E0     800.0E0");
  const std::string path = Write("extra", lines);
  EXPECT_THAT(Error(path), HasSubstr(path + ":75: text after the data"));
}

TEST_F(NistReaderTest, RejectsAFileThatIsNotNist) {
  std::vector<std::string> lines = Misra1aLines();
  lines[0] = "Some other format";
  const std::string path = Write("header", lines);
  EXPECT_THAT(Error(path), HasSubstr(path + ":1: expected \"NIST/ITL StRD\""));
  EXPECT_THAT(Error(ceres_asker::testing_util::ProgramTempDir("nist_test").Sub("no_such_file.dat")),
              HasSubstr("no_such_file.dat:0: cannot open"));
}

// ---------------------------------------------------------------------------
// Plain Ceres against the drop-in, one case per problem and start.

struct Case {
  std::string name;
  int start;
};

std::vector<Case> AllCases() {
  std::vector<Case> cases;
  for (const NistModel& m : NistModels()) {
    cases.push_back({m.name, 1});
    cases.push_back({m.name, 2});
  }
  return cases;
}

void PrintTo(const Case& c, std::ostream* os) {
  *os << c.name << " start " << c.start;
}

class NistDropInTest : public ::testing::TestWithParam<Case> {};

TEST_P(NistDropInTest, BehavesLikePlainCeres) {
  const Case& c = GetParam();
  const auto& outcomes = Outcomes(c.name, c.start);
  const Outcome& plain = outcomes.first;
  const Outcome& drop_in = outcomes.second;
  std::cout << Row(c.name, c.start, plain, drop_in) << "\n";
  SCOPED_TRACE(Row(c.name, c.start, plain, drop_in));

  EXPECT_EQ(Term(drop_in.termination), Term(plain.termination))
      << "plain: " << plain.message << "\ndrop-in: " << drop_in.message;
  EXPECT_TRUE(CostsAgree(plain.cost, drop_in.cost))
      << "final cost (evaluated at the final b): plain " << plain.cost << " (" << plain.iterations
      << " iterations), drop-in " << drop_in.cost << " (" << drop_in.iterations
      << " iterations)";
  EXPECT_TRUE(CostsAgree(plain.summary_cost, drop_in.summary_cost))
      << "summary final_cost: plain " << plain.summary_cost << ", drop-in "
      << drop_in.summary_cost;
  if (plain.solved()) {
    EXPECT_GE(drop_in.lre, 4.0)
        << "plain Ceres reaches LRE " << plain.lre << "; the drop-in "
        << drop_in.lre;
  }
}

INSTANTIATE_TEST_SUITE_P(
    Nist, NistDropInTest, ::testing::ValuesIn(AllCases()),
    [](const ::testing::TestParamInfo<Case>& info) {
      return info.param.name + "_Start" + std::to_string(info.param.start);
    });

// How many problems each solver solves (LRE >= 4), per start.
TEST(NistCounts, DropInSolvesAtLeastAsManyAsPlainCeres) {
  const int n = static_cast<int>(NistModels().size());
  for (int start = 1; start <= 2; ++start) {
    int plain_solved = 0;
    int drop_in_solved = 0;
    for (const NistModel& m : NistModels()) {
      const auto& o = Outcomes(m.name, start);
      std::cout << Row(m.name, start, o.first, o.second) << "\n";
      plain_solved += o.first.solved();
      drop_in_solved += o.second.solved();
    }
    std::cout << "NIST start " << start << ": plain " << plain_solved << "/"
              << n << ", drop-in " << drop_in_solved << "/" << n << "\n";
    EXPECT_GE(drop_in_solved, plain_solved) << "start " << start;
  }
}

}  // namespace
}  // namespace ceres_asker_tests
