#pragma once
// `jointrigd token`: manages the HTTP API's access tokens in the daemon's database, which may be
// in use by a running daemon (it sees the change at once).
//
//   jointrigd token create --role viewer|operator|admin [--name NAME]
//   jointrigd token list
//   jointrigd token revoke NAME
//
// with, anywhere, --db PATH and --config FILE (the database is found as jointrigd finds it:
// --db, else the config file's [database] path, else ./jointrig.db) and --json. create prints
// the secret once. Exit status: 0 success, 2 bad input (the message names the field: name,
// role, --db, ...), 1 any other failure.

namespace jointrig {

/// argv[0] is "token" (jointrigd's main passes argc - 1, argv + 1).
int token_main(int argc, char** argv);

}  // namespace jointrig
