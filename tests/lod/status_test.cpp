#include <catch2/catch.hpp>

#include "tetlod/lod/status.h"

using tetlod::Status;
using tetlod::StatusCode;
using tetlod::StatusOr;

TEST_CASE("status: ok and error carry code and message") {
  Status ok = Status::ok();
  CHECK(ok.isOk());
  CHECK(ok.toString() == "ok");
  Status bad(StatusCode::kParseError, "a.msh:3: expected 4 indices");
  CHECK_FALSE(bad.isOk());
  CHECK(bad.toString() == "parse_error: a.msh:3: expected 4 indices");
  CHECK(bad.withContext("reading").message() == "reading: a.msh:3: expected 4 indices");
}

TEST_CASE("status: StatusOr holds a value or an error") {
  StatusOr<int> v(7);
  REQUIRE(v.isOk());
  CHECK(*v == 7);
  StatusOr<int> e(Status(StatusCode::kTruncated, "x"));
  CHECK_FALSE(e.isOk());
  CHECK(e.status().code() == StatusCode::kTruncated);
}
