// anchord: the perceptual-anchoring daemon. Everything is in anchoring::cli.
#include "anchoring/cli/cli.h"

int main(int argc, char** argv) { return anchoring::cli::Main(argc, argv); }
