#include "daemon/auth.hpp"

#include <openssl/crypto.h>
#include <openssl/evp.h>
#include <openssl/rand.h>

#include <stdexcept>

namespace tf::host::daemon {

namespace {

constexpr int kPbkdf2Iterations = 60000;

std::string hex(const unsigned char* p, std::size_t n) {
  static const char* d = "0123456789abcdef";
  std::string s;
  for (std::size_t i = 0; i < n; ++i) {
    s += d[p[i] >> 4];
    s += d[p[i] & 15];
  }
  return s;
}

std::string pbkdf2(const std::string& password, const std::string& salt, int iterations) {
  unsigned char out[32];
  if (PKCS5_PBKDF2_HMAC(password.data(), static_cast<int>(password.size()),
                        reinterpret_cast<const unsigned char*>(salt.data()), static_cast<int>(salt.size()), iterations,
                        EVP_sha256(), sizeof out, out) != 1)
    throw std::runtime_error("PBKDF2 failed");
  return hex(out, sizeof out);
}

// "pbkdf2_sha256$ITER$SALT$HASH"
std::string hash_password(const std::string& password) {
  const std::string salt = random_token(16);
  return "pbkdf2_sha256$" + std::to_string(kPbkdf2Iterations) + "$" + salt + "$" + pbkdf2(password, salt, kPbkdf2Iterations);
}

bool check_password(const std::string& password, const std::string& stored) {
  const auto a = stored.find('$'), b = stored.find('$', a + 1), c = stored.find('$', b + 1);
  if (a == std::string::npos || b == std::string::npos || c == std::string::npos) return false;
  const int iter = std::stoi(stored.substr(a + 1, b - a - 1));
  const std::string want = stored.substr(c + 1), got = pbkdf2(password, stored.substr(b + 1, c - b - 1), iter);
  return want.size() == got.size() && CRYPTO_memcmp(want.data(), got.data(), got.size()) == 0;
}

}  // namespace

std::string to_string(Role r) {
  switch (r) {
    case Role::kViewer: return "viewer";
    case Role::kOperator: return "operator";
    case Role::kAdmin: return "admin";
  }
  return "viewer";
}

std::optional<Role> role_from_string(const std::string& s) {
  if (s == "viewer") return Role::kViewer;
  if (s == "operator") return Role::kOperator;
  if (s == "admin") return Role::kAdmin;
  return std::nullopt;
}

std::string sha256_hex(const std::string& bytes) {
  unsigned char md[EVP_MAX_MD_SIZE];
  unsigned int n = 0;
  if (EVP_Digest(bytes.data(), bytes.size(), md, &n, EVP_sha256(), nullptr) != 1) throw std::runtime_error("SHA-256 failed");
  return hex(md, n);
}

std::string random_token(int bytes) {
  std::string buf(static_cast<std::size_t>(bytes), '\0');
  if (RAND_bytes(reinterpret_cast<unsigned char*>(buf.data()), bytes) != 1) throw std::runtime_error("no random bytes");
  return hex(reinterpret_cast<const unsigned char*>(buf.data()), buf.size());
}

Auth::Auth(Store& store, Options options) : store_(store), opt_(options) {}

nlohmann::json Auth::bootstrap() {
  if (!store_.users().empty()) return nullptr;
  const std::string password = random_token(9);
  set_password("admin", Role::kAdmin, password);
  const std::string key = create_api_key("bootstrap-admin", Role::kAdmin);
  store_.audit("daemon", "bootstrap", {{"user", "admin"}, {"api_key", "bootstrap-admin"}});
  return {{"user", "admin"}, {"password", password}, {"api_key", key}};
}

void Auth::set_password(const std::string& user, Role role, const std::string& password) {
  if (password.size() < 8) throw std::invalid_argument("the password must have at least 8 characters");
  store_.upsert_user(user, to_string(role), hash_password(password));
}

std::string Auth::create_api_key(const std::string& name, Role role) {
  const std::string key = "tfk_" + random_token(24);
  store_.insert_api_key(name, to_string(role), sha256_hex(key));
  return key;
}

std::optional<Principal> Auth::from_api_key(const std::string& key) {
  auto row = store_.api_key_by_hash(sha256_hex(key));
  if (!row) return std::nullopt;
  return Principal{"key:" + (*row)["name"].get<std::string>(), *role_from_string((*row)["role"].get<std::string>()), false, ""};
}

std::optional<Principal> Auth::from_token(const std::string& token) {
  std::lock_guard lk(mu_);
  auto it = tokens_.find(token);
  if (it == tokens_.end()) return std::nullopt;
  if (std::chrono::steady_clock::now() > it->second.expires) {
    tokens_.erase(it);
    return std::nullopt;
  }
  return it->second.who;
}

std::optional<Principal> Auth::from_oneshot(const std::string& token) {
  std::lock_guard lk(mu_);
  auto it = oneshots_.find(token);
  if (it == oneshots_.end()) return std::nullopt;
  Session s = it->second;
  oneshots_.erase(it);  // one use, whether or not it was still valid
  if (std::chrono::steady_clock::now() > s.expires) return std::nullopt;
  return s.who;
}

Auth::LoginResult Auth::login(const std::string& user, const std::string& password, const std::string& remote_addr) {
  LoginResult r;
  const auto now = std::chrono::steady_clock::now();
  {
    std::lock_guard lk(mu_);
    auto& f = failures_[remote_addr];
    if (now < f.locked_until) {
      r.locked = true;
      r.retry_after_s = std::chrono::duration<double>(f.locked_until - now).count();
      return r;
    }
  }
  auto row = store_.user(user);
  const bool good = row && check_password(password, (*row)["password_hash"].get<std::string>());
  std::lock_guard lk(mu_);
  auto& f = failures_[remote_addr];
  if (!good) {
    if (++f.count >= opt_.max_failed_logins) {
      f.locked_until = now + std::chrono::duration_cast<std::chrono::steady_clock::duration>(std::chrono::duration<double>(opt_.lockout_s));
      f.count = 0;
      r.locked = true;
      r.retry_after_s = opt_.lockout_s;
    }
    return r;
  }
  f.count = 0;
  r.ok = true;
  r.role = *role_from_string((*row)["role"].get<std::string>());
  r.token = random_token(24);
  r.csrf_token = random_token(16);
  tokens_[r.token] = Session{Principal{user, r.role, false, r.csrf_token},
                             now + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                       std::chrono::duration<double>(opt_.token_lifetime_s))};
  return r;
}

void Auth::logout(const std::string& token) {
  std::lock_guard lk(mu_);
  tokens_.erase(token);
}

std::string Auth::issue_oneshot(const Principal& p) {
  std::lock_guard lk(mu_);
  const auto now = std::chrono::steady_clock::now();
  for (auto it = oneshots_.begin(); it != oneshots_.end();) it = now > it->second.expires ? oneshots_.erase(it) : std::next(it);
  const std::string t = random_token(16);
  Principal q = p;
  q.cookie_session = false;
  oneshots_[t] = Session{q, now + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                      std::chrono::duration<double>(opt_.oneshot_lifetime_s))};
  return t;
}

}  // namespace tf::host::daemon
