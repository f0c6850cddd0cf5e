#include <iostream>

#include "ecotraj/experiments/cli/cli.h"

int main(int argc, char** argv) {
  return ecotraj::cli::Run(std::vector<std::string>(argv + 1, argv + argc), std::cout, std::cerr);
}
