#include "server/http/http_server.hpp"

#include <algorithm>
#include <atomic>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/post.hpp>
#include <boost/asio/ssl.hpp>
#include <boost/asio/steady_timer.hpp>
#include <boost/asio/thread_pool.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <charconv>
#include <future>
#include <map>
#include <thread>

#include "server/api/convert.hpp"
#include "server/common/log.hpp"
#include "server/http/event_queue.hpp"
#include "server/net/listen_address.hpp"

namespace basintwin::server {

namespace asio = boost::asio;
namespace beast = boost::beast;
namespace http = beast::http;
using tcp = asio::ip::tcp;

namespace {

using Request = http::request<http::string_body>;
using Response = http::response<http::string_body>;

// What the server's shutdown needs of a session, whatever its stream (plain or TLS).
class SessionBase {
 public:
  virtual ~SessionBase() = default;
  virtual void close() = 0;
};

// What the sessions share: the core, the options and the registry of live sessions (used
// on the io thread only).
struct Shared {
  ServiceCore& core;
  HttpServerOptions options;
  asio::io_context& io;
  Router router;
  std::map<SessionBase*, std::weak_ptr<SessionBase>> sessions;
  // Runs the router's core calls (HttpServerOptions::request_threads).
  asio::thread_pool& requests;
};

using TlsStream = asio::ssl::stream<tcp::socket>;

// The TCP socket under a session's stream.
tcp::socket& tcp_of(tcp::socket& socket) { return socket; }
tcp::socket& tcp_of(TlsStream& stream) { return stream.next_layer(); }

// One connection: requests answered in turn (keep-alive), or, after GET /api/v1/events,
// an event stream until the client goes away or the server shuts down.
// Stream: tcp::socket (HTTP) or TlsStream (HTTPS, after a server handshake).
template <typename Stream>
class Session : public SessionBase, public std::enable_shared_from_this<Session<Stream>> {
 public:
  Session(Stream stream, Shared& shared) : socket_(std::move(stream)), shared_(shared) {}

  void start() {
    shared_.sessions[this] = this->weak_from_this();
    if constexpr (std::is_same_v<Stream, TlsStream>) {
      socket_.async_handshake(asio::ssl::stream_base::server,
                              [self = this->shared_from_this()](beast::error_code error) {
                                if (error) {
                                  self->close();  // not TLS, or a certificate the client refused
                                  return;
                                }
                                self->read_request();
                              });
    } else {
      read_request();
    }
  }

  // Ends the subscriptions (no callback runs after this returns) and the connection.
  void close() override {
    subscriptions_.clear();
    keepalive_timer_.cancel();
    beast::error_code ignored;
    tcp_of(socket_).shutdown(tcp::socket::shutdown_both, ignored);
    tcp_of(socket_).close(ignored);
  }

  ~Session() {
    subscriptions_.clear();
    shared_.sessions.erase(this);
  }

 private:
  void read_request() {
    parser_.emplace();
    parser_->body_limit(shared_.options.max_body_bytes);
    http::async_read(socket_, buffer_, *parser_,
                     [self = this->shared_from_this()](beast::error_code error, std::size_t) {
                       self->on_request(error);
                     });
  }

  void on_request(beast::error_code error) {
    if (error == http::error::end_of_stream || error == asio::error::operation_aborted) {
      close();
      return;
    }
    if (error) {
      if (error == http::error::body_limit) {
        respond(Response{}, 413, "RESOURCE_EXHAUSTED",
                "body = more than " + std::to_string(shared_.options.max_body_bytes) +
                    " bytes: too large",
                "body", false);
      } else {
        close();
      }
      return;
    }
    auto request = std::make_shared<const Request>(parser_->release());
    HttpTarget target = parse_target(std::string(request->target()));
    const std::string path = std::move(target.path);
    const Query query = std::move(target.query);
    if (auto refused =
            shared_.router.refuse(path, std::string((*request)[http::field::authorization]))) {
      write(response_of(*request, std::move(*refused)));
      return;
    }
    if (path == "/api/v1/events") {
      try {
        if (request->method() != http::verb::get) {
          throw ServiceError(
              ErrorCode::kNotFound,
              "method = " + std::string(request->method_string()) + ": /api/v1/events takes GET");
        }
        start_events(query);
      } catch (const ServiceError& e) {
        write(error_response(*request, e));
      }
      return;
    }
    // The core call runs on the request pool, so a long one (spectra of many parts, a large
    // upload) holds only its own connection; the answer is written back on the io thread.
    asio::post(shared_.requests, [self = this->shared_from_this(), request, path, query]() mutable {
      auto response = std::make_shared<Response>(answer(self->shared_, *request, path, query));
      asio::io_context& io = self->shared_.io;
      // The session moves on with the answer: this thread keeps no reference, so a session
      // always ends on the io thread (its registry is the io thread's).
      asio::post(io, [self = std::move(self), response] { self->write(std::move(*response)); });
    });
  }

  // The router's reply (its error reply for whatever it threw). On a request thread.
  static Response answer(Shared& shared, const Request& request, const std::string& path,
                         const Query& query) {
    return response_of(request,
                       shared.router.answer(request.method(), path, query, request.body()));
  }

  static Response response_of(const Request& request, HttpReply reply) {
    Response response{http::status::ok, request.version()};
    response.result(static_cast<unsigned>(reply.status));
    response.set(http::field::content_type, reply.content_type);
    if (reply.status == 401) response.set(http::field::www_authenticate, "Bearer");
    response.body() = std::move(reply.body);
    response.keep_alive(request.keep_alive());
    return response;
  }

  static Response error_response(const Request& request, const ServiceError& error) {
    return response_of(request, Router::error_reply(error));
  }

  void respond(Response response, int status, std::string_view code, const std::string& message,
               const std::string& field, bool keep_alive) {
    fill_error(response, status, code, message, field, keep_alive);
    write(std::move(response));
  }

  static void fill_error(Response& response, int status, std::string_view code,
                         const std::string& message, const std::string& field, bool keep_alive) {
    response.result(static_cast<unsigned>(status));
    if (response.version() == 0) response.version(11);
    response.set(http::field::content_type, "application/json");
    if (status == 401) response.set(http::field::www_authenticate, "Bearer");
    response.body() = error_body(code, message, field);
    response.keep_alive(keep_alive);
  }

  void write(Response response) {
    response.set(http::field::server, "basintwin-server");
    response.prepare_payload();
    auto message = std::make_shared<Response>(std::move(response));
    http::async_write(
        socket_, *message,
        [self = this->shared_from_this(), message](beast::error_code error, std::size_t) {
          if (error || !message->keep_alive()) {
            self->close();
            return;
          }
          self->read_request();
        });
  }

  // GET /api/v1/events?run=ID,ID&batch=ID&calibration=ID: the subscriptions, then the
  // stream's header; each update is one event "run", "batch" or "calibration" whose data is
  // the JSON mapping of basintwin.v1.Run, Batch or Calibration (without details). Throws
  // (before anything is written) for a bad or unknown id. With none of them: every run and
  // batch, with no initial snapshot, and every deletion as an event "deleted" whose data is
  // {"batchIds": [...], "runIds": [...]}.
  void start_events(const Query& query) {
    allow_only_parameters(query, {"run", "batch", "calibration"});
    const auto runs = split_list(query_value(query, "run").value_or(""), ',');
    const auto batches = split_list(query_value(query, "batch").value_or(""), ',');
    const auto calibrations = split_list(query_value(query, "calibration").value_or(""), ',');
    if (!calibrations.empty() && shared_.options.calibrations == nullptr) {
      throw ServiceError(ErrorCode::kNotFound,
                         "calibration = " + calibrations.front() +
                             ": this server runs no calibrations (no calibration engine)");
    }
    const auto on_run = [self = this->weak_from_this(), &io = shared_.io](const RunRecord& record) {
      v1::Run run;
      to_proto(record, &run);
      post_event(io, self, "run:" + std::to_string(record.id), "run", message_json(run));
    };
    const auto on_batch = [self = this->weak_from_this(),
                           &io = shared_.io](const BatchRecord& record) {
      v1::Batch batch;
      to_proto(record, &batch);
      post_event(io, self, "batch:" + std::to_string(record.id), "batch", message_json(batch));
    };
    const auto on_calibration = [self = this->weak_from_this(),
                                 &io = shared_.io](const CalibrationRecord& record) {
      v1::Calibration calibration;
      to_proto(record, &calibration);
      post_event(io, self, "calibration:" + std::to_string(record.id), "calibration",
                 message_json(calibration));
    };
    // A deletion's batches and runs (the all-changes stream only), int64 ids as strings as in
    // the JSON of Run and Batch. Each deletion its own event: none replaces another unsent.
    const auto on_deleted = [self = this->weak_from_this(), &io = shared_.io,
                             count = std::make_shared<std::atomic<std::uint64_t>>(0)](
                                const DeletedRecords& deleted) {
      const auto ids = [](const std::vector<std::int64_t>& values) {
        std::string out = "[";
        for (std::size_t i = 0; i < values.size(); ++i) {
          out += (i ? ",\"" : "\"") + std::to_string(values[i]) + "\"";
        }
        return out + "]";
      };
      post_event(
          io, self, "deleted:" + std::to_string(++*count), "deleted",
          "{\"batchIds\":" + ids(deleted.batch_ids) + ",\"runIds\":" + ids(deleted.run_ids) + "}");
    };
    std::vector<Subscription> subscriptions;
    if (runs.empty() && batches.empty() && calibrations.empty()) {
      subscriptions.push_back(shared_.core.watch_all(on_run, on_batch, on_deleted));
    }
    for (const auto& text : runs) {
      subscriptions.push_back(shared_.core.watch_run(parse_query_id("run", text), on_run));
    }
    for (const auto& text : batches) {
      subscriptions.push_back(shared_.core.watch_batch(parse_query_id("batch", text), on_batch));
    }
    for (const auto& text : calibrations) {
      subscriptions.push_back(
          shared_.options.calibrations->watch(parse_query_id("calibration", text), on_calibration));
    }
    streaming_ = true;
    // Every id is known: the header goes first (the first events are posted behind it).
    in_flight_ =
        "HTTP/1.1 200 OK\r\nServer: basintwin-server\r\nContent-Type: text/event-stream\r\n"
        "Cache-Control: no-cache\r\nConnection: close\r\n\r\n";
    subscriptions_ = std::move(subscriptions);
    write_in_flight();
    schedule_keepalive();
    // Reading detects the client going away (EOF): the stream then ends.
    socket_.async_read_some(asio::buffer(discard_), [self = this->shared_from_this()](
                                                        beast::error_code error, std::size_t) {
      if (error) self->close();
    });
  }

  // On a hub thread: hands the event to the io thread, where the session takes it if it
  // is still there. Touches nothing of the session itself.
  static void post_event(asio::io_context& io, const std::weak_ptr<Session>& self, std::string key,
                         const char* type, const std::string& data) {
    std::string event = std::string("event: ") + type + "\ndata: " + data + "\n\n";
    asio::post(io, [self, key = std::move(key), event = std::move(event)]() mutable {
      if (auto session = self.lock()) session->enqueue(key, std::move(event));
    });
  }

  void enqueue(const std::string& key, std::string event) {
    // Not streaming: a later id was refused, and the error response owns the connection.
    if (!streaming_ || !tcp_of(socket_).is_open()) return;
    if (!pending_.push(key, std::move(event))) {
      log_line("http", "an event stream fell " + std::to_string(pending_.pending()) +
                           " runs and batches behind; closing it (the client lists again)");
      close();
      return;
    }
    if (!writing_) write_next();
  }

  // ": keepalive" every keepalive_interval, so proxies and clients see a live stream.
  void schedule_keepalive() {
    keepalive_timer_.expires_after(shared_.options.keepalive_interval);
    keepalive_timer_.async_wait([self = this->weak_from_this()](beast::error_code error) {
      const auto session = self.lock();
      if (error || !session || !tcp_of(session->socket_).is_open()) return;
      session->enqueue(":keepalive", ": keepalive\n\n");
      session->schedule_keepalive();
    });
  }

  void write_next() {
    if (writing_) return;
    auto next = pending_.pop();
    if (!next) return;
    in_flight_ = std::move(*next);
    write_in_flight();
  }

  void write_in_flight() {
    writing_ = true;
    asio::async_write(socket_, asio::buffer(in_flight_),
                      [self = this->shared_from_this()](beast::error_code error, std::size_t) {
                        self->writing_ = false;
                        if (error) {
                          self->close();
                          return;
                        }
                        self->write_next();
                      });
  }

  Stream socket_;
  Shared& shared_;
  beast::flat_buffer buffer_;
  std::optional<http::request_parser<http::string_body>> parser_;
  bool streaming_ = false;
  bool writing_ = false;
  // The text being written (the header, then one event at a time) and what waits behind it.
  std::string in_flight_;
  EventQueue pending_{shared_.options.max_pending_events};
  asio::steady_timer keepalive_timer_{tcp_of(socket_).get_executor()};
  std::vector<Subscription> subscriptions_;
  char discard_[512] = {};
};

tcp::endpoint endpoint_of(const std::string& listen) {
  const auto colon = listen.rfind(':');
  if (colon == std::string::npos) {
    throw std::invalid_argument("http-listen = " + listen + ": must be HOST:PORT");
  }
  std::string host = listen.substr(0, colon);
  if (host.size() >= 2 && host.front() == '[' && host.back() == ']') {
    host = host.substr(1, host.size() - 2);
  }
  if (host == "localhost") host = "127.0.0.1";
  const std::string port_text = listen.substr(colon + 1);
  int port = -1;
  const auto [end, error] =
      std::from_chars(port_text.data(), port_text.data() + port_text.size(), port);
  if (error != std::errc() || end != port_text.data() + port_text.size() || port < 0 ||
      port > 65535) {
    throw std::invalid_argument("http-listen = " + listen + ": the port must be in [0, 65535]");
  }
  boost::system::error_code parse_error;
  const auto address = asio::ip::make_address(host, parse_error);
  if (parse_error) {
    throw std::invalid_argument("http-listen = " + listen +
                                ": the host must be an IP address or localhost");
  }
  return {address, static_cast<unsigned short>(port)};
}

RouterOptions router_options(const HttpServerOptions& options) {
  return {options.auth_token, options.static_dir, options.catalog, options.calibrations};
}

}  // namespace

struct HttpServer::Impl {
  Impl(ServiceCore& core, HttpServerOptions options)
      : io(std::make_unique<asio::io_context>(1)),
        requests(static_cast<std::size_t>(std::max(1, options.request_threads))),
        shared{core, options, *io, Router(core, router_options(options)), {}, requests},
        acceptor(std::in_place, *io) {}
  // The request pool finishes its core calls; then the acceptor, then the io_context
  // (destroying the handlers still queued, and with them their sessions) go while `shared`
  // is alive.
  ~Impl() {
    requests.join();
    acceptor.reset();
    io.reset();
  }

  void accept() {
    acceptor->async_accept([this](beast::error_code error, tcp::socket socket) {
      if (error) {
        if (error != asio::error::operation_aborted) {
          log_line("http", "accept failed: " + error.message());
          accept();
        }
        return;
      }
      if (tls) {
        std::make_shared<Session<TlsStream>>(TlsStream(std::move(socket), *tls), shared)->start();
      } else {
        std::make_shared<Session<tcp::socket>>(std::move(socket), shared)->start();
      }
      accept();
    });
  }

  std::unique_ptr<asio::io_context> io;
  asio::thread_pool requests;
  Shared shared;
  std::optional<tcp::acceptor> acceptor;
  // HTTPS when the server has a certificate.
  std::optional<asio::ssl::context> tls;
  std::thread thread;
  int port = 0;
  bool stopped = false;
};

HttpServer::HttpServer(ServiceCore& core, HttpServerOptions options) {
  if (!options.auth_token && !is_loopback_listen_address(options.listen)) {
    throw std::invalid_argument("http-listen = " + options.listen +
                                ": listening beyond loopback needs --auth-token-file");
  }
  const tcp::endpoint endpoint = endpoint_of(options.listen);
  impl_ = std::make_unique<Impl>(core, std::move(options));
  if (const auto& files = impl_->shared.options.tls) {
    auto& context = impl_->tls.emplace(asio::ssl::context::tls_server);
    context.set_options(asio::ssl::context::default_workarounds | asio::ssl::context::no_sslv2 |
                        asio::ssl::context::no_sslv3 | asio::ssl::context::no_tlsv1 |
                        asio::ssl::context::no_tlsv1_1);
    beast::error_code tls_error;
    context.use_certificate_chain(asio::buffer(files->cert_pem), tls_error);
    if (!tls_error) {
      context.use_private_key(asio::buffer(files->key_pem), asio::ssl::context::pem, tls_error);
    }
    if (tls_error) {
      throw std::invalid_argument("tls-cert = " + files->cert_file.string() +
                                  ": the HTTPS gateway cannot use it with --tls-key " +
                                  files->key_file.string() + " (" + tls_error.message() + ")");
    }
  }
  beast::error_code error;
  impl_->acceptor->open(endpoint.protocol(), error);
  if (!error) impl_->acceptor->set_option(asio::socket_base::reuse_address(true), error);
  if (!error) impl_->acceptor->bind(endpoint, error);
  if (!error) impl_->acceptor->listen(asio::socket_base::max_listen_connections, error);
  if (error) {
    throw std::runtime_error("http-listen = " + impl_->shared.options.listen +
                             ": cannot listen there (" + error.message() + ")");
  }
  impl_->port = impl_->acceptor->local_endpoint().port();
  impl_->accept();
  impl_->thread = std::thread([this] { impl_->io->run(); });
}

HttpServer::~HttpServer() { shutdown(); }

int HttpServer::port() const { return impl_->port; }

void HttpServer::shutdown() {
  if (!impl_ || impl_->stopped) return;
  impl_->stopped = true;
  // On the io thread (after any core call in flight): stop accepting and close every
  // connection; their subscriptions end, so no watch callback posts afterwards.
  std::promise<void> closed;
  asio::post(*impl_->io, [this, &closed] {
    beast::error_code ignored;
    impl_->acceptor->close(ignored);
    std::vector<std::shared_ptr<SessionBase>> sessions;
    for (auto& [pointer, weak] : impl_->shared.sessions) {
      if (auto session = weak.lock()) sessions.push_back(std::move(session));
    }
    for (auto& session : sessions) session->close();
    closed.set_value();
  });
  // Bounded, in case the io thread is gone (it never should be).
  closed.get_future().wait_for(std::chrono::seconds(10));
  impl_->io->stop();
  if (impl_->thread.joinable()) impl_->thread.join();
  // No core call of a request outlives shutdown (their answers have nowhere to go now).
  impl_->requests.join();
}

}  // namespace basintwin::server
