#pragma once
/// @file http_server.h
/// The local HTTP server of `vfkit view`: GET / (the page), /app.js (its script),
/// /scene.json (the scene of scene.h) and, when given a live source, /live.json (the latest
/// sample of a running `vfkit serve`); anything else is 404, any other method 405. One
/// request per connection (Connection: close), served one at a time: a viewer for one user,
/// not a web server.

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>

namespace vfkit::view {

class HttpServer {
 public:
  /// Binds `address`:`port` (port 0: any free port). Throws std::runtime_error naming the
  /// address if it cannot.
  /// `live` (may be empty) answers /live.json, on the server's thread.
  HttpServer(const std::string& address, std::uint16_t port, std::string scene_json,
             std::function<std::string()> live = {});
  ~HttpServer();
  HttpServer(const HttpServer&) = delete;
  HttpServer& operator=(const HttpServer&) = delete;

  /// The port bound (the one chosen when asked for 0).
  std::uint16_t port() const noexcept;
  /// Serves until `stop` is set (checked at least every 200 ms).
  void run(const std::atomic<bool>& stop);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace vfkit::view
