#include "daemon/api.hpp"

#include <httplib.h>
#include <spdlog/spdlog.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

#include "daemon/api_error.hpp"
#include "daemon/recipe_fields.hpp"

namespace tf::host::daemon {

namespace fs = std::filesystem;

namespace {

using Handler = std::function<nlohmann::json(const httplib::Request&, httplib::Response&, const Principal&)>;

void send_json(httplib::Response& res, int status, const nlohmann::json& body) {
  res.status = status;
  res.set_header("Cache-Control", "no-store");
  res.set_content(body.dump(), "application/json");
}

void send_error(httplib::Response& res, int status, const std::string& message, const nlohmann::json& extra = nullptr) {
  nlohmann::json e = {{"code", status}, {"message", message}};
  if (!extra.is_null()) e["details"] = extra;
  send_json(res, status, {{"error", e}});
}

std::string cookie(const httplib::Request& req, const std::string& name) {
  const std::string all = req.get_header_value("Cookie");
  std::size_t pos = 0;
  while (pos < all.size()) {
    auto end = all.find(';', pos);
    if (end == std::string::npos) end = all.size();
    std::string kv = all.substr(pos, end - pos);
    while (!kv.empty() && kv[0] == ' ') kv.erase(0, 1);
    if (kv.rfind(name + "=", 0) == 0) return kv.substr(name.size() + 1);
    pos = end + 1;
  }
  return "";
}

nlohmann::json parse_body(const httplib::Request& req) {
  if (req.body.empty()) return nlohmann::json::object();
  try {
    return nlohmann::json::parse(req.body);
  } catch (const nlohmann::json::parse_error& e) {
    throw ApiError(400, std::string("the request body is not valid JSON (") + e.what() + "): send a JSON object");
  }
}

std::vector<std::string> split_names(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ','))
    if (!item.empty()) out.push_back(item);
  return out;
}

std::int64_t id_of(const httplib::Request& req, int i = 1) { return std::stoll(req.matches[static_cast<std::size_t>(i)].str()); }

std::string mime_for(const fs::path& p) {
  const std::string e = p.extension().string();
  if (e == ".png") return "image/png";
  if (e == ".json") return "application/json";
  if (e == ".pdf") return "application/pdf";
  if (e == ".html") return "text/html; charset=utf-8";
  if (e == ".css") return "text/css";
  if (e == ".js") return "text/javascript";
  if (e == ".svg") return "image/svg+xml";
  if (e == ".obj" || e == ".mtl" || e == ".txt") return "text/plain";
  return "application/octet-stream";
}

}  // namespace

Api::Api(DaemonCore& core) : core_(core), svr_(std::make_unique<httplib::Server>()) {
  auto& svr = *svr_;
  svr.new_task_queue = [] { return new httplib::ThreadPool(48); };
  svr.set_payload_max_length(static_cast<std::size_t>(core_.options().max_upload_mb * 1024 * 1024));
  svr.set_read_timeout(30, 0);
  svr.set_write_timeout(30, 0);

  const auto allowed_origin = [this](const httplib::Request& req, const std::string& origin) {
    if (origin == "http://" + req.get_header_value("Host")) return true;  // the console itself
    for (const auto& o : core_.options().allowed_origins)
      if (o == origin) return true;
    return false;
  };

  // Origin allow-list before any route: a browser page from elsewhere gets nothing.
  svr.set_pre_routing_handler([allowed_origin](const httplib::Request& req, httplib::Response& res) {
    const std::string origin = req.get_header_value("Origin");
    if (origin.empty()) return httplib::Server::HandlerResponse::Unhandled;
    if (!allowed_origin(req, origin)) {
      send_error(res, 403, "origin " + origin + " is not allowed: start thermoformd with --allow-origin " + origin + " to permit it");
      return httplib::Server::HandlerResponse::Handled;
    }
    if (origin != "http://" + req.get_header_value("Host")) {
      // CORS for an explicitly listed origin; credentials (cookies) are never allowed cross-origin.
      res.set_header("Access-Control-Allow-Origin", origin);
      res.set_header("Vary", "Origin");
      res.set_header("Access-Control-Allow-Headers", "Content-Type, Authorization, X-Api-Key");
      res.set_header("Access-Control-Allow-Methods", "GET, POST, PUT, DELETE");
    }
    if (req.method == "OPTIONS") {
      res.status = 204;
      return httplib::Server::HandlerResponse::Handled;
    }
    return httplib::Server::HandlerResponse::Unhandled;
  });

  svr.set_error_handler([](const httplib::Request& req, httplib::Response& res) {
    if (!res.body.empty()) return;
    if (res.status == 404) send_error(res, 404, "no such endpoint: " + req.method + " " + req.path + " (docs/api.md lists them)");
    else if (res.status == 413) send_error(res, 413, "the request is larger than the daemon accepts: upload a smaller file or raise --max-upload-mb");
    else send_error(res, res.status, "request failed with HTTP " + std::to_string(res.status));
  });

  // Who is calling: API key, bearer token, cookie session (+CSRF), or a one-use token.
  const auto authenticate = [this](const httplib::Request& req, bool allow_oneshot) -> std::optional<Principal> {
    Auth& auth = core_.auth();
    if (req.has_header("X-Api-Key")) {
      auto p = auth.from_api_key(req.get_header_value("X-Api-Key"));
      if (!p) throw ApiError(401, "the API key is not valid: check X-Api-Key");
      return p;
    }
    const std::string authz = req.get_header_value("Authorization");
    if (authz.rfind("Bearer ", 0) == 0) {
      const std::string t = authz.substr(7);
      if (auto p = auth.from_token(t)) return p;
      if (auto p = auth.from_api_key(t)) return p;
      throw ApiError(401, "the bearer token is not valid or has expired: log in again");
    }
    if (allow_oneshot && req.has_param("token")) {
      auto p = auth.from_oneshot(req.get_param_value("token"));
      if (!p) throw ApiError(401, "the one-use token is not valid, was used already or has expired: get a new one from /api/access/oneshot_token");
      return p;
    }
    const std::string session = cookie(req, "tf_session");
    if (!session.empty()) {
      auto p = auth.from_token(session);
      if (!p) throw ApiError(401, "the login session has expired: log in again");
      p->cookie_session = true;
      if (req.method != "GET" && req.method != "HEAD" && req.get_header_value("X-CSRF-Token") != p->csrf_token)
        throw ApiError(403, "missing or wrong X-CSRF-Token for a cookie session: send the csrf_token from the login answer");
      return p;
    }
    return std::nullopt;
  };

  // One route: authorise with the minimum role, run, answer JSON; every failure is a JSON error.
  const auto route = [this, authenticate](const std::string& method, const std::string& pattern, std::optional<Role> min_role,
                                          Handler h, bool allow_oneshot = false) {
    auto wrapped = [this, authenticate, min_role, h, allow_oneshot](const httplib::Request& req, httplib::Response& res) {
      try {
        Principal who;
        if (min_role) {
          auto p = authenticate(req, allow_oneshot);
          if (!p) throw ApiError(401, "log in or send an API key (X-Api-Key) to use this endpoint");
          if (static_cast<int>(p->role) < static_cast<int>(*min_role))
            throw ApiError(403, "this needs the " + to_string(*min_role) + " role; " + p->user + " is " + to_string(p->role));
          who = *p;
        }
        nlohmann::json result = h(req, res, who);
        if (res.body.empty() && !result.is_null()) send_json(res, res.status == -1 || res.status == 0 ? 200 : res.status, {{"result", result}});
      } catch (const ApiError& e) {
        send_error(res, e.status, e.what(), e.extra);
      } catch (const RecipeError& e) {
        send_error(res, 422, e.what());
      } catch (const std::exception& e) {
        spdlog::error("{} {}: {}", req.method, req.path, e.what());
        send_error(res, 500, std::string("internal error: ") + e.what());
      }
    };
    if (method == "GET") svr_->Get(pattern, wrapped);
    else if (method == "POST") svr_->Post(pattern, wrapped);
    else if (method == "PUT") svr_->Put(pattern, wrapped);
    else if (method == "DELETE") svr_->Delete(pattern, wrapped);
  };
  const Role viewer = Role::kViewer, op = Role::kOperator, admin = Role::kAdmin;
  auto& c = core_;

  // ---------------------------------------------------------------- server and access
  route("GET", "/api/server/info", std::nullopt, [&c](auto&, auto&, auto&) { return c.server_info(); });
  route("POST", "/api/access/login", std::nullopt, [&c](const httplib::Request& req, httplib::Response& res, auto&) {
    const auto body = parse_body(req);
    if (!body.contains("user") || !body["user"].is_string() || !body.contains("password") || !body["password"].is_string())
      throw ApiError(400, "give {\"user\": \"NAME\", \"password\": \"...\"}");
    auto r = c.auth().login(body["user"], body["password"], req.remote_addr);
    if (r.locked) {
      res.set_header("Retry-After", std::to_string(static_cast<int>(r.retry_after_s + 0.999)));
      c.store().audit(body["user"], "login.locked", {{"remote_addr", req.remote_addr}});
      throw ApiError(429, "too many failed logins from " + req.remote_addr + ": wait " +
                              std::to_string(static_cast<int>(r.retry_after_s + 0.999)) + " s");
    }
    if (!r.ok) {
      c.store().audit(body["user"], "login.failed", {{"remote_addr", req.remote_addr}});
      throw ApiError(401, "wrong user name or password");
    }
    c.store().audit(body["user"], "login", {{"remote_addr", req.remote_addr}});
    res.set_header("Set-Cookie", "tf_session=" + r.token + "; Path=/; HttpOnly; SameSite=Strict; Max-Age=" +
                                     std::to_string(static_cast<int>(c.options().token_lifetime_s)));
    return nlohmann::json{{"token", r.token}, {"csrf_token", r.csrf_token}, {"role", to_string(r.role)},
                          {"user", body["user"]}, {"expires_in_s", c.options().token_lifetime_s}};
  });
  route("POST", "/api/access/logout", viewer, [&c](const httplib::Request& req, httplib::Response& res, auto&) {
    const std::string authz = req.get_header_value("Authorization");
    c.auth().logout(authz.rfind("Bearer ", 0) == 0 ? authz.substr(7) : cookie(req, "tf_session"));
    res.set_header("Set-Cookie", "tf_session=; Path=/; HttpOnly; SameSite=Strict; Max-Age=0");
    return nlohmann::json{{"logged_out", true}};
  });
  route("GET", "/api/access/whoami", viewer, [](auto&, auto&, const Principal& p) {
    return nlohmann::json{{"user", p.user}, {"role", to_string(p.role)}, {"cookie_session", p.cookie_session}};
  });
  route("GET", "/api/access/oneshot_token", viewer, [&c](auto&, auto&, const Principal& p) {
    return nlohmann::json{{"token", c.auth().issue_oneshot(p)}, {"expires_in_s", 10}};
  });
  route("POST", "/api/access/api_keys", admin, [&c](const httplib::Request& req, auto&, const Principal& p) {
    const auto body = parse_body(req);
    const auto role = body.contains("role") && body["role"].is_string() ? role_from_string(body["role"]) : std::nullopt;
    if (!body.contains("name") || !body["name"].is_string() || !role)
      throw ApiError(400, "give {\"name\": \"...\", \"role\": \"viewer\" | \"operator\" | \"admin\"}");
    const std::string key = c.auth().create_api_key(body["name"], *role);
    c.store().audit(p.user, "api_key.create", {{"name", body["name"]}, {"role", body["role"]}});
    return nlohmann::json{{"api_key", key}, {"name", body["name"]}, {"role", body["role"]}};
  });
  route("GET", "/api/access/api_keys", admin, [&c](auto&, auto&, auto&) { return c.store().api_keys(); });
  route("DELETE", R"(/api/access/api_keys/(\d+))", admin, [&c](const httplib::Request& req, auto&, const Principal& p) {
    if (!c.store().delete_api_key(id_of(req))) throw ApiError(404, "no API key " + req.matches[1].str());
    c.store().audit(p.user, "api_key.delete", {{"id", id_of(req)}});
    return nlohmann::json{{"deleted", id_of(req)}};
  });
  route("POST", "/api/access/users", admin, [&c](const httplib::Request& req, auto&, const Principal& p) {
    const auto body = parse_body(req);
    const auto role = body.contains("role") && body["role"].is_string() ? role_from_string(body["role"]) : std::nullopt;
    if (!body.contains("name") || !body["name"].is_string() || !role || !body.contains("password") || !body["password"].is_string())
      throw ApiError(400, "give {\"name\": \"...\", \"role\": \"viewer\" | \"operator\" | \"admin\", \"password\": \"...\"}");
    try {
      c.auth().set_password(body["name"], *role, body["password"]);
    } catch (const std::invalid_argument& e) {
      throw ApiError(422, e.what());
    }
    c.store().audit(p.user, "user.set", {{"name", body["name"]}, {"role", body["role"]}});
    return nlohmann::json{{"name", body["name"]}, {"role", body["role"]}};
  });
  route("GET", "/api/access/users", admin, [&c](auto&, auto&, auto&) { return c.store().users(); });
  route("GET", "/api/audit", admin, [&c](const httplib::Request& req, auto&, auto&) {
    return c.store().audit_log(req.has_param("limit") ? std::stoi(req.get_param_value("limit")) : 200);
  });

  // ---------------------------------------------------------------- status objects
  route("GET", "/api/status", viewer, [&c](auto&, auto&, auto&) { return c.hub().query({}); });
  route("GET", "/api/objects/list", viewer, [&c](auto&, auto&, auto&) { return nlohmann::json{{"objects", c.hub().names()}}; });
  route("GET", "/api/objects/query", viewer, [&c](const httplib::Request& req, auto&, auto&) {
    try {
      return nlohmann::json{{"status", c.hub().query(split_names(req.get_param_value("objects")))}, {"eventtime", now_epoch_s()}};
    } catch (const std::out_of_range& e) {
      throw ApiError(400, e.what());
    }
  });
  // Server-sent events: "status" (the full snapshot) then "status_update" events with the
  // changed fields only, Moonraker's notify_status_update in SSE clothes.
  route("GET", "/api/objects/subscribe", viewer, [&c](const httplib::Request& req, httplib::Response& res, auto&) {
    auto names = split_names(req.get_param_value("objects"));
    try {
      (void)c.hub().query(names);
    } catch (const std::out_of_range& e) {
      throw ApiError(400, e.what());
    }
    auto sub = std::make_shared<StatusHub::Subscription>(c.hub(), names, c.options().status_interval_s);
    auto first = std::make_shared<bool>(true);
    res.set_header("Cache-Control", "no-store");
    res.set_header("X-Accel-Buffering", "no");
    res.set_chunked_content_provider("text/event-stream", [sub, first](std::size_t, httplib::DataSink& sink) {
      std::string msg;
      if (*first) {
        *first = false;
        msg = "event: status\ndata: " + nlohmann::json{{"status", sub->initial()}, {"eventtime", now_epoch_s()}}.dump() + "\n\n";
      } else if (auto d = sub->next(10.0)) {
        msg = "event: status_update\ndata: " + nlohmann::json{{"status", *d}, {"eventtime", now_epoch_s()}}.dump() + "\n\n";
      } else {
        msg = ": keepalive\n\n";
      }
      if (!sink.is_writable()) return false;
      return sink.write(msg.data(), msg.size());
    });
    res.status = 200;
    return nlohmann::json(nullptr);
  }, true);

  // ---------------------------------------------------------------- recipes
  route("GET", "/api/recipes", viewer, [&c](auto&, auto&, auto&) { return c.store().recipes(); });
  route("GET", "/api/recipes/schema", viewer, [](auto&, auto&, auto&) {
    return nlohmann::json{{"controller_fields", recipe_field_schema()}, {"defaults", default_recipe()}};
  });
  route("GET", R"(/api/recipes/(\d+))", viewer, [&c](const httplib::Request& req, auto&, auto&) {
    auto r = c.store().recipe(id_of(req));
    if (!r) throw ApiError(404, "no recipe " + req.matches[1].str());
    return *r;
  });
  route("POST", "/api/recipes", op, [&c](const httplib::Request& req, httplib::Response& res, const Principal& p) {
    auto out = c.save_recipe(std::nullopt, parse_body(req), p);
    res.status = 201;
    return out;
  });
  route("PUT", R"(/api/recipes/(\d+))", op, [&c](const httplib::Request& req, auto&, const Principal& p) {
    return c.save_recipe(id_of(req), parse_body(req), p);
  });
  route("DELETE", R"(/api/recipes/(\d+))", op, [&c](const httplib::Request& req, auto&, const Principal& p) {
    c.delete_recipe(id_of(req), p);
    return nlohmann::json{{"deleted", id_of(req)}};
  });

  // ---------------------------------------------------------------- cycles and machine
  route("POST", "/api/cycles", op, [&c](const httplib::Request& req, httplib::Response& res, const Principal& p) {
    auto out = c.start_cycle(parse_body(req), p);
    res.status = 201;
    return out;
  });
  route("GET", "/api/cycles", viewer, [&c](const httplib::Request& req, auto&, auto&) {
    const int limit = req.has_param("limit") ? std::clamp(std::stoi(req.get_param_value("limit")), 1, 1000) : 50;
    const int offset = req.has_param("offset") ? std::max(0, std::stoi(req.get_param_value("offset"))) : 0;
    return nlohmann::json{{"cycles", c.store().cycles(limit, offset)}, {"totals", c.store().cycle_totals()}};
  });
  route("GET", "/api/cycles/totals", viewer, [&c](auto&, auto&, auto&) { return c.store().cycle_totals(); });
  route("GET", R"(/api/cycles/(\d+))", viewer, [&c](const httplib::Request& req, auto&, auto&) {
    auto r = c.store().cycle(id_of(req));
    if (!r) throw ApiError(404, "no cycle " + req.matches[1].str());
    return *r;
  });
  route("GET", R"(/api/cycles/(\d+)/telemetry)", viewer, [&c](const httplib::Request& req, auto&, auto&) {
    if (!c.store().cycle(id_of(req))) throw ApiError(404, "no cycle " + req.matches[1].str());
    const std::int64_t after = req.has_param("after") ? std::stoll(req.get_param_value("after")) : -1;
    return nlohmann::json{{"samples", c.store().cycle_telemetry(id_of(req), after)}};
  });
  route("POST", "/api/machine/abort", op, [&c](auto&, auto&, const Principal& p) { return c.abort_cycle(p); });
  route("POST", "/api/machine/emergency_stop", op, [&c](auto&, auto&, const Principal& p) { return c.emergency_stop(p); });
  route("POST", "/api/machine/reset", op, [&c](auto&, auto&, const Principal& p) { return c.reset(p); });
  route("POST", "/api/alarms/acknowledge", op, [&c](const httplib::Request& req, auto&, const Principal& p) {
    return c.acknowledge_alarms(parse_body(req), p);
  });
  route("POST", "/api/hil/command", op, [&c](const httplib::Request& req, auto&, const Principal& p) {
    return c.hil_command(parse_body(req), p);
  });

  // ---------------------------------------------------------------- batches
  route("POST", "/api/batches", op, [&c](const httplib::Request& req, httplib::Response& res, const Principal& p) {
    auto out = c.start_batch(parse_body(req), p);
    res.status = 201;
    return out;
  });
  route("GET", "/api/batches/current", viewer, [&c](auto&, auto&, auto&) { return c.hub().get("batch"); });
  route("GET", R"(/api/batches/(\d+))", viewer, [&c](const httplib::Request& req, auto&, auto&) {
    auto b = c.store().batch(id_of(req));
    if (!b) throw ApiError(404, "no batch " + req.matches[1].str());
    return *b;
  });
  route("POST", R"(/api/batches/(\d+)/sheet_loaded)", op, [&c](const httplib::Request& req, auto&, const Principal& p) {
    return c.sheet_loaded(id_of(req), parse_body(req), p);
  });
  route("POST", R"(/api/batches/(\d+)/cancel)", op, [&c](const httplib::Request& req, auto&, const Principal& p) {
    return c.cancel_batch(id_of(req), p);
  });

  // ---------------------------------------------------------------- jobs
  route("POST", "/api/jobs", op, [&c](const httplib::Request& req, httplib::Response& res, const Principal& p) {
    if (!req.is_multipart_form_data())
      throw ApiError(400, "upload the model as multipart/form-data: a \"model\" file, optional \"assets\" files (MTL, textures), \"params\" (JSON) and \"sha256\"");
    if (!req.has_file("model")) throw ApiError(400, "the upload has no \"model\" file part");
    const auto& m = req.get_file_value("model");
    UploadedFile model{m.filename, m.content};
    std::vector<UploadedFile> assets;
    auto range = req.files.equal_range("assets");
    for (auto it = range.first; it != range.second; ++it) assets.push_back({it->second.filename, it->second.content});
    nlohmann::json params = nlohmann::json::object();
    if (req.has_file("params")) {
      try {
        params = nlohmann::json::parse(req.get_file_value("params").content);
      } catch (const nlohmann::json::parse_error& e) {
        throw ApiError(400, std::string("\"params\" is not valid JSON: ") + e.what());
      }
    }
    const std::string sha = req.has_file("sha256") ? req.get_file_value("sha256").content : "";
    const std::string name = req.has_file("name") ? req.get_file_value("name").content : "";
    auto job = c.jobs().create(name, model, assets, params, sha, p.user);
    c.store().audit(p.user, "job.create", {{"job_id", job["id"]}, {"model", model.filename}, {"sha256", job["sha256"]}});
    res.status = 201;
    return job;
  });
  route("GET", "/api/jobs", viewer, [&c](auto&, auto&, auto&) { return c.store().jobs(); });
  route("GET", R"(/api/jobs/(\d+))", viewer, [&c](const httplib::Request& req, auto&, auto&) { return c.jobs().get(id_of(req)); });
  route("POST", R"(/api/jobs/(\d+)/cancel)", op, [&c](const httplib::Request& req, auto&, const Principal& p) {
    c.jobs().cancel(id_of(req));
    c.store().audit(p.user, "job.cancel", {{"job_id", id_of(req)}});
    return nlohmann::json{{"cancelled", id_of(req)}};
  });
  route("DELETE", R"(/api/jobs/(\d+))", op, [&c](const httplib::Request& req, auto&, const Principal& p) {
    c.jobs().remove(id_of(req));
    c.store().audit(p.user, "job.delete", {{"job_id", id_of(req)}});
    return nlohmann::json{{"deleted", id_of(req)}};
  });
  route("GET", R"(/api/jobs/(\d+)/files/(.+))", viewer, [&c](const httplib::Request& req, httplib::Response& res, auto&) {
    const fs::path p = c.jobs().output_file(id_of(req), req.matches[2].str());
    std::ifstream f(p, std::ios::binary);
    std::string bytes((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
    res.status = 200;
    res.set_header("Content-Disposition", "inline; filename=\"" + p.filename().string() + "\"");
    res.set_content(bytes, mime_for(p));
    return nlohmann::json(nullptr);
  }, true);

  // ---------------------------------------------------------------- alignment (camera registration)
  route("GET", "/api/alignment", viewer, [&c](auto&, auto&, auto&) { return c.alignment().latest(); });
  route("POST", "/api/alignment/sheet", op, [&c](const httplib::Request& req, auto&, const Principal& p) {
    return c.set_alignment_job(parse_body(req), p);
  });
  route("GET", "/api/alignment/overlay.png", viewer, [&c](const httplib::Request&, httplib::Response& res, auto&) {
    const std::string png = c.alignment().overlay_png();
    if (png.empty()) throw ApiError(404, "no overlay yet: the camera has not registered a sheet");
    res.status = 200;
    res.set_content(png, "image/png");
    return nlohmann::json(nullptr);
  }, true);

  // ---------------------------------------------------------------- console
  const std::string dir = core_.options().console_dir;
  if (!dir.empty() && fs::is_directory(dir)) {
    svr.set_mount_point("/console", dir);
    svr.Get("/", [](const httplib::Request&, httplib::Response& res) { res.set_redirect("/console/index.html"); });
  } else {
    spdlog::warn("console folder {} not found: the API runs without the console (give --console-dir)", dir);
  }
  // Security headers on every answer.
  svr.set_post_routing_handler([](const httplib::Request&, httplib::Response& res) {
    res.set_header("X-Content-Type-Options", "nosniff");
    res.set_header("X-Frame-Options", "DENY");
    res.set_header("Referrer-Policy", "no-referrer");
    res.set_header("Content-Security-Policy", "default-src 'self'; img-src 'self' data: blob:; connect-src 'self'");
  });
}

Api::~Api() { stop(); }

int Api::listen(const std::string& host, int port) {
  int bound = port == 0 ? svr_->bind_to_any_port(host) : (svr_->bind_to_port(host, port) ? port : -1);
  if (bound < 0) throw std::runtime_error("cannot listen on " + host + ":" + std::to_string(port) + " (in use? pick another with --http)");
  thread_ = std::make_unique<std::thread>([this] { svr_->listen_after_bind(); });
  return bound;
}

void Api::stop() {
  if (!thread_) return;
  svr_->stop();
  thread_->join();
  thread_.reset();
}

}  // namespace tf::host::daemon
