#pragma once
// The HTTP/JSON API and the console's static files on cpp-httplib (docs/api.md). Each route
// parses its input, authorises the caller (auth.hpp), calls the core and answers JSON:
// {"result": ...} on success, {"error": {"code": HTTP status, "message": "..."}} otherwise.
#include <memory>
#include <string>

#include "daemon/daemon_core.hpp"

namespace httplib {
class Server;
}

namespace tf::host::daemon {

class Api {
 public:
  explicit Api(DaemonCore& core);
  ~Api();
  // Binds host:port (port 0: any free port) and serves on a thread; returns the bound port.
  int listen(const std::string& host, int port);
  void stop();

 private:
  DaemonCore& core_;
  std::unique_ptr<httplib::Server> svr_;
  std::unique_ptr<std::thread> thread_;
};

}  // namespace tf::host::daemon
