// anchord's command line: `anchord COMMAND [flags]`.
#ifndef ANCHORING_CLI_CLI_H_
#define ANCHORING_CLI_CLI_H_

namespace anchoring::cli {

/// Runs one command. Exit codes: 0 success, 1 a runtime failure (missing
/// file or device, port in use), 2 a usage error (unknown flag, bad value),
/// with a message on stderr naming what was wrong.
int Main(int argc, char** argv);

}  // namespace anchoring::cli

#endif  // ANCHORING_CLI_CLI_H_
