#include "libmodbus_session.hpp"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>

namespace tf::hal::detail {
namespace {

void split_seconds(double s, uint32_t& sec, uint32_t& usec) {
  if (!(s > 0)) s = 0.001;
  const double whole = std::floor(s);
  sec = static_cast<uint32_t>(whole);
  usec = static_cast<uint32_t>(std::lround((s - whole) * 1e6));
  if (usec >= 1000000) { sec += 1; usec -= 1000000; }
}

bool is_exception(int e) { return e >= EMBXILFUN && e <= EMBXGTAR; }
bool is_garbage(int e) { return e == EMBBADCRC || e == EMBBADDATA || e == EMBBADEXC || e == EMBUNKEXC || e == EMBMDATA || e == EMBBADSLAVE; }
bool is_link_error(int e) {
  return e == ECONNRESET || e == EPIPE || e == ECONNREFUSED || e == ENOTCONN || e == ECONNABORTED || e == EBADF ||
         e == ENETUNREACH || e == EHOSTUNREACH || e == EIO || e == ENXIO;
}

std::string ms_text(double s) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.0f ms", s * 1000.0);
  return buf;
}

}  // namespace

Result<void> check_request(int unit_id, std::size_t count, std::size_t max_count, std::string_view what) {
  if (unit_id < 0 || unit_id > 255) {
    return make_error(HalError::Code::kInvalidArgument,
                      std::string(what) + ": unit id " + std::to_string(unit_id) + " is outside 0…255");
  }
  if (count == 0 || count > max_count) {
    return make_error(HalError::Code::kInvalidArgument, std::string(what) + ": count " + std::to_string(count) +
                                                            " is outside 1…" + std::to_string(max_count));
  }
  return ok();
}

std::string item_text(std::string_view table, std::uint16_t address, std::size_t count) {
  char buf[64];
  if (count == 1) std::snprintf(buf, sizeof buf, "%.*s 0x%04X", static_cast<int>(table.size()), table.data(), address);
  else std::snprintf(buf, sizeof buf, "%.*s 0x%04X x%zu", static_cast<int>(table.size()), table.data(), address, count);
  return buf;
}

LibmodbusSession::LibmodbusSession(std::function<modbus_t*()> make_context, std::string description,
                                   ModbusTiming timing, bool is_tcp)
    : make_context_(std::move(make_context)), description_(std::move(description)), timing_(timing), is_tcp_(is_tcp) {
  if (timing_.retries < 0) timing_.retries = 0;
}

LibmodbusSession::~LibmodbusSession() {
  drop_link();
  if (ctx_) modbus_free(ctx_);
}

void LibmodbusSession::drop_link() {
  if (ctx_ && connected_) modbus_close(ctx_);
  connected_ = false;
}

Result<void> LibmodbusSession::ensure_connected() {
  if (connected_) return ok();
  if (!ctx_) {
    errno = 0;
    ctx_ = make_context_();
    if (!ctx_) {
      const int e = errno;
      return make_error(HalError::Code::kInvalidConfig,
                        "cannot set up " + description_ + ": " + (e ? modbus_strerror(e) : "invalid parameters"));
    }
    // We retry and reconnect ourselves, with errors surfaced; libmodbus's own recovery
    // would hide them (and sleeps).
    modbus_set_error_recovery(ctx_, MODBUS_ERROR_RECOVERY_NONE);
    uint32_t sec = 0, usec = 0;
    split_seconds(timing_.response_timeout_s, sec, usec);
    modbus_set_response_timeout(ctx_, sec, usec);
    split_seconds(timing_.byte_timeout_s, sec, usec);
    modbus_set_byte_timeout(ctx_, sec, usec);
  }
  if (modbus_connect(ctx_) == -1) {
    const int e = errno;
    const auto code = (!is_tcp_ && (e == ENOENT || e == ENODEV)) ? HalError::Code::kNotFound
                                                                  : HalError::Code::kDisconnected;
    return make_error(code, std::string("cannot connect (") + modbus_strerror(e) + ")");
  }
  connected_ = true;
  if (ever_connected_) ++stats_.reconnects;
  ever_connected_ = true;
  return ok();
}

Result<void> LibmodbusSession::run(int unit_id, std::string_view what, const std::string& item, int expected,
                                   const std::function<int(modbus_t*)>& op) {
  ++stats_.requests;
  const std::string label = (what.empty() ? std::string("request") : std::string(what)) + " (unit " +
                            std::to_string(unit_id) + ", " + item + ") on " + description_;
  const int attempts = 1 + timing_.retries;
  HalError last;
  for (int attempt = 0; attempt < attempts; ++attempt) {
    if (attempt > 0) ++stats_.retries;
    if (auto c = ensure_connected(); !c) {
      last = HalError{c.error().code, label + ": " + c.error().message};
      if (c.error().code == HalError::Code::kInvalidConfig || c.error().code == HalError::Code::kNotFound) break;
      continue;
    }
    modbus_set_slave(ctx_, unit_id);
    errno = 0;
    const int rc = op(ctx_);
    if (rc == expected) return ok();
    const int e = rc < 0 ? errno : EMBMDATA;
    if (is_exception(e)) {
      ++stats_.failures;
      return make_error(HalError::Code::kBadResponse,
                        label + ": device answered with Modbus exception " + std::to_string(e - MODBUS_ENOBASE) +
                            " (" + modbus_strerror(e) + ")");
    }
    if (e == ETIMEDOUT) {
      last = HalError{HalError::Code::kTimeout, label + ": timeout after " + ms_text(timing_.response_timeout_s) +
                                                    " (" + modbus_strerror(e) + ")"};
      // A late answer would be taken for the next request's: drop the link (TCP) or the
      // bytes in flight (RTU).
      if (is_tcp_) drop_link();
      else modbus_flush(ctx_);
    } else if (is_garbage(e)) {
      last = HalError{HalError::Code::kBadResponse, label + ": invalid response (" + std::string(modbus_strerror(e)) + ")"};
      if (is_tcp_) drop_link();
      else modbus_flush(ctx_);
    } else if (is_link_error(e) || is_tcp_) {
      last = HalError{HalError::Code::kDisconnected, label + ": link broken (" + std::string(modbus_strerror(e)) + ")"};
      drop_link();
    } else {
      last = HalError{HalError::Code::kIo, label + ": " + std::string(modbus_strerror(e))};
      drop_link();
    }
  }
  ++stats_.failures;
  if (attempts > 1) last.message += " [" + std::to_string(attempts) + " attempts]";
  return last;
}

}  // namespace tf::hal::detail
