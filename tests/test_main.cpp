// The one doctest main shared by every test executable. ctest runs each test case by its name
// (doctest_discover_tests: --test-case=NAME); a name that the discovery splits (CMake lists
// split at ';') would match no test case and pass having run nothing, so a run whose filter
// matched no test case fails, naming the cause.
#define DOCTEST_CONFIG_IMPLEMENT
#include <doctest/doctest.h>

#include <cstdio>

namespace {

int test_cases_started = 0;

// Counts the test cases that start; reports nothing.
struct StartedTestCases : doctest::IReporter {
  explicit StartedTestCases(const doctest::ContextOptions&) {}
  void report_query(const doctest::QueryData&) override {}
  void test_run_start() override {}
  void test_run_end(const doctest::TestRunStats&) override {}
  void test_case_start(const doctest::TestCaseData&) override { ++test_cases_started; }
  void test_case_reenter(const doctest::TestCaseData&) override {}
  void test_case_end(const doctest::CurrentTestCaseStats&) override {}
  void test_case_exception(const doctest::TestCaseException&) override {}
  void subcase_start(const doctest::SubcaseSignature&) override {}
  void subcase_end() override {}
  void log_assert(const doctest::AssertData&) override {}
  void log_message(const doctest::MessageData&) override {}
  void test_case_skipped(const doctest::TestCaseData&) override {}
};
DOCTEST_REGISTER_LISTENER("started_test_cases", 1, StartedTestCases);

}  // namespace

int main(int argc, char** argv) {
  doctest::Context context(argc, argv);
  const int result = context.run();
  if (context.shouldExit()) return result;  // --help, --list-test-cases, ...
  if (result == 0 && test_cases_started == 0) {
    std::fprintf(stderr,
                 "no test case matched the filter: a test case name with ';' is split by ctest's discovery "
                 "(doctest_discover_tests), so give it none\n");
    return 1;
  }
  return result;
}
