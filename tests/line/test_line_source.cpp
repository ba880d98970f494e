// Line mode's byte sources and the TCP sender: what is sent arrives byte for byte, in order; a
// closed peer is seen by both ends; a file is read whole and then ends.
#include <gtest/gtest.h>

#include <chrono>
#include <fstream>
#include <string>

#include "support/test_files.hpp"
#include "spraypath/error.hpp"
#include "spraypath/line_source.hpp"

namespace sp = spraypath;
using namespace std::chrono_literals;

namespace {
// Reads from `s` until `want` bytes came or `tries` waits passed.
std::string readAtLeast(sp::ByteSource& s, std::size_t want, int tries = 200) {
  std::string got;
  for (int i = 0; i < tries && got.size() < want; ++i) (void)s.read(got, 10ms);
  return got;
}
}  // namespace

TEST(LineSource, WhatTheSinkSendsTheListenerReads) {
  sp::SourceOptions o;
  o.kind = sp::SourceOptions::Kind::tcp;
  o.listen = true, o.port = 0, o.reconnect = false;
  sp::ByteSource source(o);
  ASSERT_GT(source.port(), 0);
  std::string sent;
  for (int i = 0; i < 5000; ++i) sent += static_cast<char>(i * 7 % 256);  // every byte value, binary
  {
    sp::ByteSink sink("127.0.0.1", source.port());
    EXPECT_TRUE(sink.send(sent.substr(0, 1234)));
    EXPECT_TRUE(sink.send(sent.substr(1234)));
    EXPECT_EQ(readAtLeast(source, sent.size()), sent);
  }
  // The sender went away: the listener sees the end (reconnect off).
  std::string rest;
  sp::ReadStatus st = sp::ReadStatus::timeout;
  for (int i = 0; i < 200 && st != sp::ReadStatus::disconnected && st != sp::ReadStatus::end; ++i) st = source.read(rest, 10ms);
  EXPECT_TRUE(st == sp::ReadStatus::disconnected || st == sp::ReadStatus::end);
  EXPECT_TRUE(rest.empty());
}

TEST(LineSource, ASinkWithNoListenerIsAnErrorAfterItsPatience) {
  // A port that was free a moment ago: bind a listener to port 0, note it, close it.
  int port = 0;
  {
    sp::SourceOptions o;
    o.kind = sp::SourceOptions::Kind::tcp;
    o.listen = true, o.port = 0;
    port = sp::ByteSource(o).port();
  }
  try {
    sp::ByteSink sink("127.0.0.1", port, 300ms, 50ms);
    ADD_FAILURE() << "connected to a closed port";
  } catch (const sp::Error& e) {
    EXPECT_EQ(e.kind(), sp::ErrorKind::output);
    EXPECT_NE(std::string(e.what()).find("cannot connect"), std::string::npos) << e.what();
  }
  EXPECT_THROW(sp::ByteSink("127.0.0.1", 0), sp::Error);
  EXPECT_THROW(sp::ByteSink("127.0.0.1", 70000), sp::Error);
}

TEST(LineSource, AFileIsReadWholeThenEnds) {
  const auto d = sp::testing::scratchDir("line_source", true);
  std::string bytes(3 << 20, 'x');  // more than one read's chunk
  bytes[12345] = '\0', bytes.back() = 'y';
  std::ofstream(d / "stream.bin", std::ios::binary) << bytes;
  sp::SourceOptions o;
  o.path = d / "stream.bin";
  sp::ByteSource s(o);
  std::string got;
  sp::ReadStatus st = sp::ReadStatus::data;
  for (int i = 0; i < 100 && st != sp::ReadStatus::end; ++i) st = s.read(got, 10ms);
  EXPECT_EQ(st, sp::ReadStatus::end);
  EXPECT_EQ(got, bytes);
  o.path = d / "missing.bin";
  EXPECT_THROW(sp::ByteSource{o}, sp::Error);
}
