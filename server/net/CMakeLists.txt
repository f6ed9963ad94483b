# basintwin::server_net: what both transports check the same way: the TLS certificate and
# key (read and matched with OpenSSL at start-up), the loopback-unless-token listen rule, and
# the bearer-token compare (one constant-time rule for gRPC metadata and HTTP headers).
basintwin_add_library(basintwin_server_net ALIAS server_net
  SOURCES tls.cpp bearer.cpp listen_address.cpp
  DEPS OpenSSL::SSL OpenSSL::Crypto)

basintwin_add_test(bearer LABEL unit DEPS basintwin::server_net)
basintwin_add_test(listen_address LABEL unit DEPS basintwin::server_net)
