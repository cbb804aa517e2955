#include "http_server.h"

#include <chrono>
#include <stdexcept>
#include <string_view>

#include <boost/asio/ip/tcp.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>

#include "page.h"

namespace vfkit::view {
namespace {

namespace asio = boost::asio;
namespace beast = boost::beast;
namespace http = beast::http;
using tcp = asio::ip::tcp;

http::response<http::string_body> respond(const http::request<http::string_body>& request,
                                          const std::string& scene_json,
                                          const std::function<std::string()>& live) {
  http::response<http::string_body> response;
  response.version(request.version());
  response.keep_alive(false);
  response.set(http::field::server, "vfkit view");
  response.set(http::field::cache_control, "no-store");
  const std::string_view target(request.target().data(), request.target().size());
  const std::string_view path = target.substr(0, target.find('?'));
  if (request.method() != http::verb::get && request.method() != http::verb::head) {
    response.result(http::status::method_not_allowed);
    response.set(http::field::content_type, "text/plain");
    response.body() = "only GET\n";
  } else if (path == "/" || path == "/index.html") {
    response.set(http::field::content_type, "text/html; charset=utf-8");
    response.body() = std::string(index_html());
  } else if (path == "/app.js") {
    response.set(http::field::content_type, "text/javascript; charset=utf-8");
    response.body() = std::string(app_js());
  } else if (path == "/scene.json") {
    response.set(http::field::content_type, "application/json");
    response.body() = scene_json;
  } else if (path == "/live.json" && live) {
    response.set(http::field::content_type, "application/json");
    response.body() = live();
  } else {
    response.result(http::status::not_found);
    response.set(http::field::content_type, "text/plain");
    response.body() = "not found\n";
  }
  if (response.result_int() == 0) response.result(http::status::ok);
  response.prepare_payload();
  if (request.method() == http::verb::head) response.body().clear();
  return response;
}

}  // namespace

struct HttpServer::Impl {
  asio::io_context io;
  tcp::acceptor acceptor{io};
  std::string scene_json;
  std::function<std::string()> live;
};

HttpServer::HttpServer(const std::string& address, std::uint16_t port, std::string scene_json,
                       std::function<std::string()> live)
    : impl_(std::make_unique<Impl>()) {
  impl_->scene_json = std::move(scene_json);
  impl_->live = std::move(live);
  boost::system::error_code ec;
  const asio::ip::address ip = asio::ip::make_address(address, ec);
  if (ec) throw std::runtime_error("not an IP address: " + address);
  const tcp::endpoint endpoint(ip, port);
  tcp::acceptor& a = impl_->acceptor;
  a.open(endpoint.protocol(), ec);
  if (!ec) a.set_option(asio::socket_base::reuse_address(true), ec);
  if (!ec) a.bind(endpoint, ec);
  if (!ec) a.listen(asio::socket_base::max_listen_connections, ec);
  if (ec) {
    throw std::runtime_error("cannot listen on " + address + ":" + std::to_string(port) + ": " +
                             ec.message());
  }
}

HttpServer::~HttpServer() = default;

std::uint16_t HttpServer::port() const noexcept { return impl_->acceptor.local_endpoint().port(); }

void HttpServer::run(const std::atomic<bool>& stop) {
  Impl& s = *impl_;
  while (!stop.load()) {
    // Accept with a deadline, so that `stop` is seen.
    tcp::socket socket(s.io);
    bool accepted = false;
    s.acceptor.async_accept(socket, [&](const boost::system::error_code& ec) { accepted = !ec; });
    s.io.restart();
    s.io.run_for(std::chrono::milliseconds(200));
    if (!accepted) {
      s.acceptor.cancel();
      s.io.restart();
      s.io.run();  // completes the cancelled accept
      continue;
    }
    // Read and answer on the stream's own deadline: a client that connects and sends nothing
    // (or reads nothing) is dropped after 5 s.
    beast::tcp_stream stream(std::move(socket));
    beast::flat_buffer buffer;
    http::request<http::string_body> request;
    http::response<http::string_body> response;
    stream.expires_after(std::chrono::seconds(5));
    http::async_read(
        stream, buffer, request, [&](const boost::system::error_code& ec, std::size_t) {
          if (ec) return;
          response = respond(request, s.scene_json, s.live);
          stream.expires_after(std::chrono::seconds(5));
          http::async_write(stream, response, [&](const boost::system::error_code&, std::size_t) {
            boost::system::error_code ignored;
            stream.socket().shutdown(tcp::socket::shutdown_send, ignored);
          });
        });
    s.io.restart();
    s.io.run();
  }
}

}  // namespace vfkit::view
