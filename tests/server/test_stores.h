// The store suite runs on both engines (store.h): a test written as TEST_P on StoreTest (or a
// fixture derived from it) runs once on SQLite in a fresh folder and once on PostgreSQL in a
// fresh schema of the throwaway server the `postgres` CTest fixture starts
// (tests/cluster/postgres_server.py). The server's URL comes from GLINT_TEST_POSTGRES (a URL) or
// GLINT_TEST_POSTGRES_FILE (a file holding one); a PostgreSQL instance without either fails,
// naming them, rather than pass unseen.
#pragma once

#include <gtest/gtest.h>
#include <libpq-fe.h>
#include <unistd.h>

#include <atomic>
#include <cctype>
#include <cstdlib>
#include <fstream>
#include <memory>
#include <ostream>
#include <string>

#include "glint/server/store.h"
#include "test_dirs.h"

namespace glint::server {

enum class Backend { Sqlite, Postgres };

inline void PrintTo(Backend b, std::ostream* os) {
  *os << (b == Backend::Sqlite ? "Sqlite" : "Postgres");
}

inline std::string backendName(const testing::TestParamInfo<Backend>& info) {
  return info.param == Backend::Sqlite ? "Sqlite" : "Postgres";
}

/// The test server's URL, or "" when none is named.
inline std::string testPostgresUrl() {
  if (const char* url = std::getenv("GLINT_TEST_POSTGRES"); url && *url) return url;
  if (const char* file = std::getenv("GLINT_TEST_POSTGRES_FILE"); file && *file) {
    std::ifstream in(file);
    std::string url;
    std::getline(in, url);
    return url;
  }
  return "";
}

/// A fresh, empty schema on the test server and the URL that opens a store in it ("" and a
/// failure when there is no server).
inline std::string freshPostgresLocation(const std::string& name) {
  const std::string base = testPostgresUrl();
  if (base.empty()) {
    ADD_FAILURE() << "no PostgreSQL for the store suite: set GLINT_TEST_POSTGRES=postgresql://... "
                     "or GLINT_TEST_POSTGRES_FILE (ctest starts one: the postgres fixture)";
    return "";
  }
  static std::atomic<int> counter{0};
  std::string schema = "t_" + std::to_string(::getpid()) + "_" + std::to_string(counter++) + "_";
  for (char c : name) schema += std::isalnum(static_cast<unsigned char>(c)) ? c : '_';
  PGconn* conn = PQconnectdb(base.c_str());
  if (PQstatus(conn) != CONNECTION_OK) {
    ADD_FAILURE() << "cannot connect to " << base << ": " << PQerrorMessage(conn);
    PQfinish(conn);
    return "";
  }
  PQsetNoticeProcessor(
      conn, [](void*, const char*) {}, nullptr);
  const std::string sql =
      "DROP SCHEMA IF EXISTS " + schema + " CASCADE; CREATE SCHEMA " + schema + ";";
  PGresult* r = PQexec(conn, sql.c_str());
  const bool ok = PQresultStatus(r) == PGRES_COMMAND_OK;
  if (!ok) ADD_FAILURE() << "cannot create schema " << schema << ": " << PQerrorMessage(conn);
  PQclear(r);
  PQfinish(conn);
  if (!ok) return "";
  return base + (base.find('?') == std::string::npos ? "?" : "&") + "options=-csearch_path%3D" +
         schema;
}

class StoreTest : public testing::TestWithParam<Backend> {
 protected:
  /// Where a fresh, empty store of this test's engine opens.
  std::string freshLocation(const std::string& name) {
    return GetParam() == Backend::Sqlite ? freshTestDir("suite-" + name)
                                         : freshPostgresLocation(name);
  }
  /// Opens the store at `location` (a failure when it cannot).
  std::unique_ptr<Store> openAt(const std::string& location, StoreOptions options = {}) {
    if (location.empty()) return nullptr;
    Result<std::unique_ptr<Store>> store = Store::open(location, std::move(options));
    EXPECT_TRUE(store.ok()) << store.error();
    return store ? std::move(store.value()) : nullptr;
  }
  /// A fresh store of this test's engine.
  std::unique_ptr<Store> openFresh(const std::string& name, StoreOptions options = {}) {
    return openAt(freshLocation(name), std::move(options));
  }
};

}  // namespace glint::server

/// Runs the TEST_Ps of `Suite` on both engines ("Suite.Test/Sqlite", "Suite.Test/Postgres").
#define GLINT_ON_BOTH_STORES(Suite)                                                               \
  INSTANTIATE_TEST_SUITE_P(                                                                       \
      , Suite, testing::Values(glint::server::Backend::Sqlite, glint::server::Backend::Postgres), \
      glint::server::backendName)
