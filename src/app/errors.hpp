#pragma once
// How an exception that ends a command is reported: one place for main() and for the child
// process that reads an unchecked HDF5 file (app/unchecked_read.hpp).

namespace headstart::app {

/// Call inside a catch block: prints the exception being handled as `headstart: error: ...`
/// (bad input: InputError, a bad option) or `headstart: ...` (anything else) on stderr and
/// returns the exit code, 2 for bad input and 1 otherwise.
int ReportCurrentException();

/// Flushes stdout and returns `code`, unless the output could not be written (a full disk, a
/// closed stream): then says so on stderr and returns 2 for a command that would have returned 0,
/// so that a report redirected into a full disk does not pass for done.
int WithOutputWritten(int code);

}  // namespace headstart::app
