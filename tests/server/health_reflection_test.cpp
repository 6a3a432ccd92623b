// The standard services next to PlannerService: grpc.health.v1.Health reports SERVING, and
// server reflection lists PlannerService and serves its file descriptor. The test has no
// generated code for these protocols (gRPC's Debian package ships none): it speaks them as raw
// bytes through a generic stub, encoding the tiny requests by hand and decoding the answers with
// protobuf's schema-less UnknownFieldSet, as a client that never saw the .proto would.
#include <gmock/gmock.h>
#include <google/protobuf/descriptor.pb.h>
#include <google/protobuf/unknown_field_set.h>
#include <grpcpp/generic/generic_stub.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>

#include "generic_call.h"
#include "service_fixture.h"

namespace rescueplan::server::testing {
namespace {

using namespace std::chrono_literals;

// A length-delimited field `number` holding `value` (protobuf wire format).
std::string LengthDelimited(int number, const std::string& value) {
  std::string out(1, char((number << 3) | 2));
  std::size_t n = value.size();
  do {
    unsigned char b = n & 0x7f;
    n >>= 7;
    out.push_back(char(n ? b | 0x80 : b));
  } while (n);
  return out + value;
}

class HealthReflectionTest : public ServiceFixture {
 protected:
  // One unary call by method name with raw request bytes.
  grpc::Status Unary(const std::string& method, const std::string& request, std::string* response) {
    return RawUnary(channel_, method, request, response);
  }

  // One request on a bidi stream, its one response.
  grpc::Status BidiOnce(const std::string& method, const std::string& request,
                        std::string* response) {
    grpc::GenericStub stub(channel_);
    grpc::CompletionQueue cq;
    grpc::ClientContext ctx;
    SetDeadline(&ctx, 20s);
    CompletionWaiter w(&cq);
    auto call = stub.PrepareCall(&ctx, method, &cq);
    call->StartCall(reinterpret_cast<void*>(1));
    EXPECT_TRUE(w.Wait(1));
    call->Write(FromBytes(request), reinterpret_cast<void*>(2));
    EXPECT_TRUE(w.Wait(2));
    call->WritesDone(reinterpret_cast<void*>(3));
    EXPECT_TRUE(w.Wait(3));
    grpc::ByteBuffer out;
    call->Read(&out, reinterpret_cast<void*>(4));
    EXPECT_TRUE(w.Wait(4));
    grpc::Status status;
    call->Finish(&status, reinterpret_cast<void*>(5));
    w.Wait(5);
    Drain(&cq);
    *response = ToBytes(out);
    return status;
  }
};

TEST_F(HealthReflectionTest, HealthReportsServing) {
  // HealthCheckRequest{service = ""} is the empty message; HealthCheckResponse{status = 1}
  // is SERVING.
  std::string response;
  grpc::Status st = Unary("/grpc.health.v1.Health/Check", "", &response);
  ASSERT_TRUE(st.ok()) << st.error_message();
  google::protobuf::UnknownFieldSet fields;
  ASSERT_TRUE(fields.ParseFromString(response));
  ASSERT_EQ(fields.field_count(), 1);
  EXPECT_EQ(fields.field(0).number(), 1);
  EXPECT_EQ(fields.field(0).varint(), 1u);  // SERVING.
}

TEST_F(HealthReflectionTest, HealthAnswersForThePlannerServiceByName) {
  // HealthCheckRequest{service = "rescueplan.v1.PlannerService"} (field 1).
  std::string response;
  grpc::Status st = Unary("/grpc.health.v1.Health/Check",
                          LengthDelimited(1, "rescueplan.v1.PlannerService"), &response);
  ASSERT_TRUE(st.ok()) << st.error_message();
  google::protobuf::UnknownFieldSet fields;
  ASSERT_TRUE(fields.ParseFromString(response));
  ASSERT_EQ(fields.field_count(), 1);
  EXPECT_EQ(fields.field(0).varint(), 1u);  // SERVING.
  // An unknown service name is still NOT_FOUND (the standard's answer).
  st = Unary("/grpc.health.v1.Health/Check", LengthDelimited(1, "no.such.Service"), &response);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::NOT_FOUND);
}

TEST_F(HealthReflectionTest, ReflectionOffAnswersUnimplementedAndHealthStaysOpen) {
  StopServer();
  ServerConfig c = TestConfig();
  c.reflection = false;
  StartServer(c);
  std::string response;
  grpc::Status st =
      RawStream(channel_, "/grpc.reflection.v1alpha.ServerReflection/ServerReflectionInfo",
                {LengthDelimited(7, "*")}, &response);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::UNIMPLEMENTED);
  EXPECT_TRUE(Unary("/grpc.health.v1.Health/Check", "", &response).ok());
}

TEST_F(HealthReflectionTest, HealthNeedsNoTokenWhenTheServiceDoes) {
  StopServer();
  char path[] = "/tmp/rescueplan-tokens-XXXXXX";
  const int fd = mkstemp(path);
  ASSERT_GE(fd, 0);
  const std::string line =
      "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad alpha\n";  // "abc"
  ASSERT_EQ(::write(fd, line.data(), line.size()), ssize_t(line.size()));
  ::close(fd);
  ServerConfig c = TestConfig();
  c.auth_tokens_file = path;
  StartServer(c);
  std::remove(path);
  std::string response;
  EXPECT_TRUE(Unary("/grpc.health.v1.Health/Check", "", &response).ok());
  pb::ListSessionsResponse listed;
  EXPECT_EQ(UnaryCall(*stub_, &Stub::ListSessions, pb::ListSessionsRequest(), &listed).error_code(),
            grpc::StatusCode::UNAUTHENTICATED);
}

TEST_F(HealthReflectionTest, ReflectionListsTheServiceAndServesItsDescriptor) {
  // ServerReflectionRequest{list_services = "*"} (field 7).
  std::string response;
  grpc::Status st = BidiOnce("/grpc.reflection.v1alpha.ServerReflection/ServerReflectionInfo",
                             LengthDelimited(7, "*"), &response);
  ASSERT_TRUE(st.ok()) << st.error_message();
  google::protobuf::UnknownFieldSet top;
  ASSERT_TRUE(top.ParseFromString(response));
  std::vector<std::string> services;
  for (int i = 0; i < top.field_count(); ++i) {
    if (top.field(i).number() != 6) continue;  // list_services_response
    google::protobuf::UnknownFieldSet list;
    ASSERT_TRUE(list.ParseFromString(top.field(i).length_delimited()));
    for (int j = 0; j < list.field_count(); ++j) {  // repeated ServiceResponse service = 1
      google::protobuf::UnknownFieldSet service;
      ASSERT_TRUE(service.ParseFromString(list.field(j).length_delimited()));
      services.push_back(service.field(0).length_delimited());  // name = 1
    }
  }
  EXPECT_THAT(services, ::testing::Contains("rescueplan.v1.PlannerService"));
  EXPECT_THAT(services, ::testing::Contains("grpc.health.v1.Health"));

  // ServerReflectionRequest{file_containing_symbol = "rescueplan.v1.PlannerService"} (field 4)
  // answers FileDescriptorResponse (field 4) with serialized FileDescriptorProtos (field 1).
  st = BidiOnce("/grpc.reflection.v1alpha.ServerReflection/ServerReflectionInfo",
                LengthDelimited(4, "rescueplan.v1.PlannerService"), &response);
  ASSERT_TRUE(st.ok()) << st.error_message();
  ASSERT_TRUE(top.ParseFromString(response));
  bool found = false;
  for (int i = 0; i < top.field_count(); ++i) {
    if (top.field(i).number() != 4) continue;
    google::protobuf::UnknownFieldSet files;
    ASSERT_TRUE(files.ParseFromString(top.field(i).length_delimited()));
    ASSERT_GE(files.field_count(), 1);
    google::protobuf::FileDescriptorProto file;
    ASSERT_TRUE(file.ParseFromString(files.field(0).length_delimited()));
    EXPECT_EQ(file.package(), "rescueplan.v1");
    ASSERT_EQ(file.service_size(), 1);
    EXPECT_EQ(file.service(0).name(), "PlannerService");
    // 8 session and planning RPCs and the 4 of the mission loop.
    EXPECT_EQ(file.service(0).method_size(), 12);
    found = true;
  }
  EXPECT_TRUE(found);

  // The health service is described too, so grpcurl can call grpc.health.v1.Health/Check.
  st = BidiOnce("/grpc.reflection.v1alpha.ServerReflection/ServerReflectionInfo",
                LengthDelimited(4, "grpc.health.v1.Health"), &response);
  ASSERT_TRUE(st.ok()) << st.error_message();
  ASSERT_TRUE(top.ParseFromString(response));
  bool health = false;
  for (int i = 0; i < top.field_count(); ++i) health = health || top.field(i).number() == 4;
  EXPECT_TRUE(health) << "reflection has no descriptor for grpc.health.v1.Health";
}

}  // namespace
}  // namespace rescueplan::server::testing
