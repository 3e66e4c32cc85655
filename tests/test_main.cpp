#define CATCH_CONFIG_RUNNER
#include <catch2/catch.hpp>

int main(int argc, char* argv[]) {
  Catch::Session session;
  // File names as tags ([#test_planner]) let ctest run one area at a time.
  session.configData().filenamesAsTags = true;
  if (const int rc = session.applyCommandLine(argc, argv); rc != 0) return rc;
  // Always, whatever the command line says (Catch2 2.13 takes one --warn):
  // a filter that matches no case fails instead of passing, and so does a
  // case that asserts nothing.
  session.configData().warnings = static_cast<Catch::WarnAbout::What>(
      session.configData().warnings | Catch::WarnAbout::NoTests | Catch::WarnAbout::NoAssertions);
  return session.run();
}
