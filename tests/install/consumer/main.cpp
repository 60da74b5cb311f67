// Reads a scenario with the installed library and prints its name and the link parameters' E.
#include <cstdio>

#include "scenario/scenario.hpp"

int main(int argc, char** argv) {
  if (argc != 2) return 2;
  const satdem::Scenario s = satdem::load_scenario(argv[1], {});
  std::printf("%s: E = %g Pa\n", s.name.c_str(), s.params.E);
  return s.params.E > 0 ? 0 : 1;
}
