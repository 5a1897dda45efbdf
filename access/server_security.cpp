#include "access/server_security.hpp"

#include <arpa/inet.h>
#include <netinet/in.h>

#include <fstream>
#include <sstream>
#include <stdexcept>

namespace granular::access {

namespace {

std::string read_pem(const std::string& path, const char* what) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(std::string("cannot read the TLS ") + what + " " + path);
  std::ostringstream text;
  text << in.rdbuf();
  if (text.str().find("-----BEGIN ") == std::string::npos)
    throw std::runtime_error(std::string("the TLS ") + what + " " + path + " is not PEM");
  return text.str();
}

}  // namespace

bool is_loopback(std::string_view listen) {
  const std::size_t colon = listen.rfind(':');
  std::string_view host = colon == std::string_view::npos ? listen : listen.substr(0, colon);
  if (host.size() >= 2 && host.front() == '[' && host.back() == ']')
    host = host.substr(1, host.size() - 2);
  if (host == "localhost") return true;
  // A numeric address only: a name such as 127.example.org may resolve anywhere.
  const std::string text(host);
  in_addr v4{};
  if (inet_pton(AF_INET, text.c_str(), &v4) == 1) return (ntohl(v4.s_addr) >> 24) == 127;
  in6_addr v6{};
  return inet_pton(AF_INET6, text.c_str(), &v6) == 1 && IN6_IS_ADDR_LOOPBACK(&v6);
}

std::shared_ptr<grpc::ServerCredentials> server_credentials(const std::string& cert_file,
                                                            const std::string& key_file) {
  if (cert_file.empty() && key_file.empty()) return grpc::InsecureServerCredentials();
  if (cert_file.empty() || key_file.empty())
    throw std::runtime_error("TLS needs both a certificate (--tls-cert) and its key (--tls-key)");
  grpc::SslServerCredentialsOptions options;
  options.pem_key_cert_pairs.push_back(
      {read_pem(key_file, "key file"), read_pem(cert_file, "certificate file")});
  return grpc::SslServerCredentials(options);
}

std::string refusal_to_listen(std::string_view listen, bool tls, bool tokens, bool insecure) {
  if (insecure || is_loopback(listen) || (tls && tokens)) return "";
  std::string missing = !tls && !tokens ? "TLS (--tls-cert, --tls-key) and tokens (--tokens)"
                        : !tls          ? "TLS (--tls-cert, --tls-key)"
                                        : "tokens (--tokens)";
  return "listening on " + std::string(listen) + ", beyond loopback, needs " + missing +
         "; --insecure listens without them";
}

}  // namespace granular::access
