#include "access/channel.hpp"

#include "access/server_security.hpp"

#include <grpcpp/support/client_interceptor.h>

#include <cstdlib>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <vector>

namespace granular::access {

namespace {

std::string read_file(const std::string& path, const char* what) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(std::string("cannot read the ") + what + " " + path);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

std::string token_of_file(const std::string& path) {
  const std::string text = read_file(path, "token file");
  std::string line = text.substr(0, text.find('\n'));
  const std::size_t begin = line.find_first_not_of(" \t\r");
  const std::size_t end = line.find_last_not_of(" \t\r");
  if (begin == std::string::npos) throw std::runtime_error("the token file " + path + " is empty");
  return line.substr(begin, end - begin + 1);
}

const char* env(const char* name) {
  const char* value = std::getenv(name);
  return value != nullptr && *value != '\0' ? value : nullptr;
}

// Adds the authorization header to every call of the channel.
class TokenInterceptor final : public grpc::experimental::Interceptor {
 public:
  explicit TokenInterceptor(const std::string& header) : header_(header) {}
  void Intercept(grpc::experimental::InterceptorBatchMethods* methods) override {
    if (methods->QueryInterceptionHookPoint(
            grpc::experimental::InterceptionHookPoints::PRE_SEND_INITIAL_METADATA))
      methods->GetSendInitialMetadata()->insert({"authorization", header_});
    methods->Proceed();
  }

 private:
  const std::string& header_;
};

class TokenInterceptorFactory final : public grpc::experimental::ClientInterceptorFactoryInterface {
 public:
  explicit TokenInterceptorFactory(std::string token) : header_("Bearer " + std::move(token)) {}
  grpc::experimental::Interceptor* CreateClientInterceptor(
      grpc::experimental::ClientRpcInfo*) override {
    return new TokenInterceptor(header_);
  }

 private:
  std::string header_;  // lives as long as the channel, which owns the factory
};

}  // namespace

std::string resolve_server(const std::optional<std::string>& flag, const char* env) {
  std::string address, source;
  if (flag && !flag->empty()) {
    address = *flag, source = "--server";
  } else if (env != nullptr && *env != '\0') {
    address = env, source = kServerEnv;
  } else {
    return std::string(kDefaultServer);
  }
  // Only a port of digits is checked: other targets (unix:PATH, [::1], dns:///HOST) are gRPC's
  // to read.
  const std::size_t colon = address.rfind(':');
  if (address.starts_with("unix:") || colon == std::string::npos) return address;
  const std::string port = address.substr(colon + 1);
  if (port.empty() || port.find_first_not_of("0123456789") != std::string::npos) return address;
  const bool in_range = port.size() <= 5 && std::stoi(port) >= 1 && std::stoi(port) <= 65535;
  if (!in_range) {
    std::string message = source;
    message.append(" ").append(address).append(": port ").append(port);
    message.append(" is not in 1..65535");
    throw std::invalid_argument(message);
  }
  return address;
}

ClientSecurity client_security(const std::string& token_file, const std::string& ca_file) {
  ClientSecurity s;
  if (!token_file.empty()) {
    s.token = token_of_file(token_file);
  } else if (const char* file = env(kTokenFileEnv)) {
    s.token = token_of_file(file);
  } else if (const char* token = env(kTokenEnv)) {
    s.token = token;
  }
  const char* ca = !ca_file.empty() ? ca_file.c_str() : env(kTlsCaEnv);
  if (ca != nullptr) {
    s.ca_pem = read_file(ca, "CA certificate file");
    if (s.ca_pem.find("-----BEGIN CERTIFICATE-----") == std::string::npos)
      throw std::runtime_error(std::string("the CA certificate file ") + ca +
                               " holds no PEM certificate");
  }
  return s;
}

std::shared_ptr<grpc::Channel> make_channel(const std::string& target,
                                            const ClientSecurity& security,
                                            const grpc::ChannelArguments& args) {
  std::shared_ptr<grpc::ChannelCredentials> credentials;
  if (security.ca_pem.empty()) {
    // A token sent in the clear beyond this machine can be read on the way and reused.
    if (!security.token.empty() && !is_loopback(target))
      throw std::runtime_error("the token would travel unencrypted to " + target +
                               ": give the server's CA (--tls-ca or GRANULAR_TLS_CA)");
    credentials = grpc::InsecureChannelCredentials();
  } else {
    grpc::SslCredentialsOptions options;
    options.pem_root_certs = security.ca_pem;
    credentials = grpc::SslCredentials(options);
  }
  if (security.token.empty()) return grpc::CreateCustomChannel(target, credentials, args);
  std::vector<std::unique_ptr<grpc::experimental::ClientInterceptorFactoryInterface>> factories;
  factories.push_back(std::make_unique<TokenInterceptorFactory>(security.token));
  return grpc::experimental::CreateCustomChannelWithInterceptors(target, credentials, args,
                                                                 std::move(factories));
}

}  // namespace granular::access
