// Compile-cost probe (scripts/compile-cost.sh): a translation unit that only includes the
// core umbrella header.
#include <lcec/lcec.hpp>

int main() { return 0; }
