#pragma once
// Who may do what. Roles viewer < operator < admin. Credentials:
//   - API keys (X-Api-Key or Authorization: Bearer), stored as SHA-256 hashes;
//   - login tokens from POST /api/access/login (user + password, PBKDF2-SHA256 in the store),
//     short-lived (token_lifetime_s), sent as Bearer or as the tf_session cookie; cookie
//     sessions must echo their CSRF token in X-CSRF-Token on every request that changes state;
//   - one-use tokens (GET /api/access/oneshot_token) for streams and downloads, where a browser
//     cannot set headers: valid once, for oneshot_lifetime_s, with the role of their issuer.
// Repeated failed logins from one address lock that address out for lockout_s.
#include <chrono>
#include <cstdint>
#include <map>
#include <mutex>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "daemon/store.hpp"

namespace tf::host::daemon {

enum class Role { kViewer = 0, kOperator = 1, kAdmin = 2 };
std::string to_string(Role r);
std::optional<Role> role_from_string(const std::string& s);

struct Principal {
  std::string user;  // user name or "key:NAME"
  Role role = Role::kViewer;
  bool cookie_session = false;
  std::string csrf_token;  // of the cookie session
};

// Hex SHA-256 of bytes (also the upload checksum).
std::string sha256_hex(const std::string& bytes);
std::string random_token(int bytes);

class Auth {
 public:
  struct Options {
    double token_lifetime_s = 3600;
    double oneshot_lifetime_s = 10;
    int max_failed_logins = 5;
    double lockout_s = 300;
  };
  Auth(Store& store, Options options);

  // Creates the admin user and an admin API key on the first start; returns
  // {user, password, api_key} then (to be written to DATA/admin-credentials.json), else null.
  nlohmann::json bootstrap();

  std::optional<Principal> from_api_key(const std::string& key);
  std::optional<Principal> from_token(const std::string& token);
  // Consumes a one-use token.
  std::optional<Principal> from_oneshot(const std::string& token);

  struct LoginResult {
    bool ok = false;
    bool locked = false;
    double retry_after_s = 0;
    std::string token, csrf_token;
    Role role = Role::kViewer;
  };
  LoginResult login(const std::string& user, const std::string& password, const std::string& remote_addr);
  void logout(const std::string& token);
  std::string issue_oneshot(const Principal& p);

  std::string create_api_key(const std::string& name, Role role);  // returns the key (shown once)
  void set_password(const std::string& user, Role role, const std::string& password);

 private:
  struct Session {
    Principal who;
    std::chrono::steady_clock::time_point expires;
  };
  Store& store_;
  Options opt_;
  std::mutex mu_;
  std::map<std::string, Session> tokens_, oneshots_;
  struct Failures {
    int count = 0;
    std::chrono::steady_clock::time_point locked_until{};
  };
  std::map<std::string, Failures> failures_;
};

}  // namespace tf::host::daemon
