// The exceptions of the store. Bad arguments (an empty worker id, a negative page size, a filter
// that does not parse) are std::invalid_argument; everything the store itself refuses derives
// from db::Error, so that the server can map each kind onto one gRPC status.
#pragma once

#include <stdexcept>
#include <string>

namespace granular::db {

// SQLite failed (I/O, corruption, a constraint the code did not expect). `code()` is SQLite's
// extended result code, 0 when the failure did not come from SQLite.
class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& message, int code = 0)
      : std::runtime_error(message), code_(code) {}
  int code() const { return code_; }

 private:
  int code_;
};

// No study, run or artifact has that id (gRPC NOT_FOUND).
class NotFound : public Error {
 public:
  using Error::Error;
};

// The caller does not hold the run's lease (any more): another worker owns it, it expired, or
// the run left RUNNING (gRPC ABORTED). The worker must stop the run without reporting it.
class LeaseLost : public Error {
 public:
  using Error::Error;
};

// The request contradicts the stored state: a request id reused for another study, a run
// reported cancelled while its study is not (gRPC FAILED_PRECONDITION or ALREADY_EXISTS).
class Conflict : public Error {
 public:
  using Error::Error;
};

// The file was written by a newer build (its schema version is above the newest this build
// knows) or is not a granular store at all. Opening it anyway could corrupt it.
class SchemaMismatch : public Error {
 public:
  using Error::Error;
};

// The write lock stayed taken by another connection beyond every retry (SQLITE_BUSY).
class Busy : public Error {
 public:
  using Error::Error;
};

}  // namespace granular::db
