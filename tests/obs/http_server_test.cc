// HttpServer over loopback: routes, authorization before the handler, HTTPS with required
// client certificates (certificates made in the test), and a bad address.
#include "obs/http_server.h"

#include <filesystem>
#include <string>

#include "gtest/gtest.h"
#include "httplib.h"
#include "tests/rpc/test_certs.h"

namespace rmarl::obs {
namespace {

std::map<std::string, HttpHandler> Routes() {
  return {{"/hello", [](const HttpRequestInfo& r) {
             return HttpResponse{200, "text/plain", "hi " + r.peer_common_name};
           }}};
}

TEST(HttpServer, ServesRoutesAndAuthorizesFirst) {
  HttpServerOptions o;
  o.authorize = [](const HttpRequestInfo& r) {
    if (r.authorization.empty()) return 401;
    return r.authorization == "Bearer good" ? 200 : 403;
  };
  auto s = HttpServer::Start(o, Routes());
  ASSERT_TRUE(s.ok()) << s.status();
  EXPECT_FALSE((*s)->tls());
  httplib::Client c("127.0.0.1", (*s)->port());
  auto none = c.Get("/hello");
  ASSERT_TRUE(none);
  EXPECT_EQ(none->status, 401);
  EXPECT_EQ(none->get_header_value("WWW-Authenticate"), "Bearer");
  auto bad = c.Get("/hello", {{"Authorization", "Bearer wrong"}});
  ASSERT_TRUE(bad);
  EXPECT_EQ(bad->status, 403);
  auto good = c.Get("/hello", {{"Authorization", "Bearer good"}});
  ASSERT_TRUE(good);
  EXPECT_EQ(good->status, 200);
  EXPECT_EQ(good->body, "hi ");
  EXPECT_EQ(good->get_header_value("Cache-Control"), "no-store");
  auto missing = c.Get("/nope", {{"Authorization", "Bearer good"}});
  ASSERT_TRUE(missing);
  EXPECT_EQ(missing->status, 404);
}

TEST(HttpServer, MutualTlsRequiresAClientCertificateOfTheCa) {
  const std::string dir = ::testing::TempDir() + "/http_server_tls";
  std::filesystem::create_directories(dir);
  const rmarl::testing::Pem ca = rmarl::testing::MakeCa("test-ca");
  const rmarl::testing::Pem server = rmarl::testing::MakeLeaf(ca, "learner");
  const rmarl::testing::Pem client = rmarl::testing::MakeLeaf(ca, "admin");
  const rmarl::testing::Pem other_ca = rmarl::testing::MakeCa("other-ca");
  const rmarl::testing::Pem stranger = rmarl::testing::MakeLeaf(other_ca, "admin");
  auto write = [&](const std::string& name, const std::string& text) {
    rmarl::testing::WriteFile(dir + "/" + name, text);
    return dir + "/" + name;
  };
  HttpServerOptions o;
  o.tls_cert = write("server.pem", server.cert);
  o.tls_key = write("server.key", server.key);
  o.tls_ca = write("ca.pem", ca.cert);
  auto s = HttpServer::Start(o, Routes());
  ASSERT_TRUE(s.ok()) << s.status();
  EXPECT_TRUE((*s)->tls());
  const std::string client_pem = write("client.pem", client.cert);
  const std::string client_key = write("client.key", client.key);
  {
    httplib::SSLClient c("localhost", (*s)->port(), client_pem, client_key);
    c.set_ca_cert_path(o.tls_ca.c_str());
    auto r = c.Get("/hello");
    ASSERT_TRUE(r) << httplib::to_string(r.error());
    EXPECT_EQ(r->status, 200);
    EXPECT_EQ(r->body, "hi admin");  // The certificate's name reaches the handler.
  }
  {
    httplib::SSLClient c("localhost", (*s)->port());  // No client certificate.
    c.set_ca_cert_path(o.tls_ca.c_str());
    EXPECT_FALSE(c.Get("/hello"));
  }
  {
    httplib::SSLClient c("localhost", (*s)->port(), write("s.pem", stranger.cert),
                         write("s.key", stranger.key));
    c.set_ca_cert_path(o.tls_ca.c_str());
    EXPECT_FALSE(c.Get("/hello"));  // Signed by another CA.
  }
  {
    httplib::Client plain("127.0.0.1", (*s)->port());  // Plaintext against HTTPS.
    auto r = plain.Get("/hello");
    EXPECT_TRUE(!r || r->status >= 400);
  }
}

TEST(HttpServer, OptionalClientCertificateLetsATokenStandIn) {
  const std::string dir = ::testing::TempDir() + "/http_server_tls_optional";
  std::filesystem::create_directories(dir);
  const rmarl::testing::Pem ca = rmarl::testing::MakeCa("test-ca");
  const rmarl::testing::Pem server = rmarl::testing::MakeLeaf(ca, "learner");
  const rmarl::testing::Pem stranger = rmarl::testing::MakeLeaf(rmarl::testing::MakeCa("x"), "admin");
  HttpServerOptions o;
  rmarl::testing::WriteFile(o.tls_cert = dir + "/s.pem", server.cert);
  rmarl::testing::WriteFile(o.tls_key = dir + "/s.key", server.key);
  rmarl::testing::WriteFile(o.tls_ca = dir + "/ca.pem", ca.cert);
  o.require_client_cert = false;
  o.authorize = [](const HttpRequestInfo& r) { return r.authorization == "Bearer t" ? 200 : 401; };
  auto s = HttpServer::Start(o, Routes());
  ASSERT_TRUE(s.ok()) << s.status();
  httplib::SSLClient c("localhost", (*s)->port());
  c.set_ca_cert_path(o.tls_ca.c_str());
  auto no_token = c.Get("/hello");
  ASSERT_TRUE(no_token) << httplib::to_string(no_token.error());
  EXPECT_EQ(no_token->status, 401);
  auto token = c.Get("/hello", {{"Authorization", "Bearer t"}});
  ASSERT_TRUE(token);
  EXPECT_EQ(token->status, 200);
  // A certificate that is presented must still be the CA's.
  rmarl::testing::WriteFile(dir + "/x.pem", stranger.cert);
  rmarl::testing::WriteFile(dir + "/x.key", stranger.key);
  httplib::SSLClient bad("localhost", (*s)->port(), dir + "/x.pem", dir + "/x.key");
  bad.set_ca_cert_path(o.tls_ca.c_str());
  EXPECT_FALSE(bad.Get("/hello", {{"Authorization", "Bearer t"}}));
}

TEST(HttpServer, BadAddressOrCertificateIsAnError) {
  HttpServerOptions o;
  o.listen = "127.0.0.1";
  EXPECT_EQ(HttpServer::Start(o, Routes()).status().message(),
            "http listen address '127.0.0.1': expected HOST:PORT");
  o.listen = "127.0.0.1:0";
  o.tls_cert = "/no/such/cert.pem";
  o.tls_key = "/no/such/key.pem";
  EXPECT_NE(HttpServer::Start(o, Routes()).status().message().find("/no/such/cert.pem"),
            std::string::npos);
}

}  // namespace
}  // namespace rmarl::obs
