#include "core/isolated.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <csignal>
#include <cstdlib>
#include <cstring>
#include <stdexcept>

namespace sonarmap {
namespace {

IsolationLimits Limits(double timeout_s, size_t extra_memory_bytes = 0) {
    IsolationLimits limits;
    limits.timeout_s = timeout_s;
    limits.extra_memory_bytes = extra_memory_bytes;
    return limits;
}

TEST(RunIsolated, ReportsTheWorksOwnStatus) {
    EXPECT_TRUE(RunIsolated("check", Limits(10.0), [] { return Status::Ok(); }).ok());
    const Status error =
        RunIsolated("check", Limits(10.0), [] { return ParseError("a.vdb: no grid \"tsdf\""); });
    EXPECT_EQ(error.code(), ErrorCode::kParseError);
    EXPECT_EQ(error.message(), "a.vdb: no grid \"tsdf\"");
}

TEST(RunIsolated, AResultComesBackWholeAndOnlyOnSuccess) {
    IsolationLimits limits = Limits(20.0);
    limits.max_result_bytes = size_t{16} << 20;
    std::string result = "stale";
    ASSERT_TRUE(RunIsolated(
                    "check", limits,
                    [](std::string* out) {
                        out->assign(size_t{10} << 20, 'x');  // 10 MB: many pipe buffers
                        (*out)[12345] = 'y';
                        return Status::Ok();
                    },
                    &result)
                    .ok());
    ASSERT_EQ(result.size(), size_t{10} << 20);
    EXPECT_EQ(result[12345], 'y');
    EXPECT_EQ(result.back(), 'x');
    // An error brings no result, whatever the work wrote.
    const Status error = RunIsolated(
        "check", limits,
        [](std::string* out) {
            *out = "partial";
            return ParseError("a.vdb: no grid");
        },
        &result);
    EXPECT_EQ(error.message(), "a.vdb: no grid");
    EXPECT_TRUE(result.empty());
    // More than allowed is an error, not an unbounded read.
    limits.max_result_bytes = 1000;
    const Status big = RunIsolated(
        "check", limits,
        [](std::string* out) {
            out->assign(size_t{1} << 20, 'x');
            return Status::Ok();
        },
        &result);
    EXPECT_EQ(big.code(), ErrorCode::kOutOfRange);
    EXPECT_EQ(big.message(), "check returned more than 1000 bytes");
    EXPECT_TRUE(result.empty());
}

TEST(RunIsolated, TheChildsWritesStayInTheChild) {
    int value = 1;
    ASSERT_TRUE(RunIsolated("check", Limits(10.0), [&] {
                    value = 2;
                    return Status::Ok();
                }).ok());
    EXPECT_EQ(value, 1);
}

TEST(RunIsolated, ACrashIsAnErrorNamingTheSignal) {
    const Status segv = RunIsolated("a.vdb: reading it", Limits(10.0), [] {
        std::raise(SIGSEGV);
        return Status::Ok();
    });
    EXPECT_EQ(segv.code(), ErrorCode::kParseError);
    EXPECT_NE(segv.message().find("a.vdb: reading it crashed (signal 11"), std::string::npos)
        << segv.message();
    const Status abort = RunIsolated("check", Limits(10.0), []() -> Status { std::abort(); });
    EXPECT_NE(abort.message().find("check crashed (signal 6"), std::string::npos)
        << abort.message();
}

TEST(RunIsolated, AHangIsStoppedAtTheDeadline) {
    const auto start = std::chrono::steady_clock::now();
    const Status hang = RunIsolated("check", Limits(0.5), []() -> Status {
        volatile bool forever = true;
        while (forever) {
        }
        return Status::Ok();
    });
    const double took_s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    EXPECT_EQ(hang.code(), ErrorCode::kParseError);
    EXPECT_NE(hang.message().find("check did not finish within 0.5 s (stopped)"), std::string::npos)
        << hang.message();
    EXPECT_GE(took_s, 0.45);
    EXPECT_LT(took_s, 5.0);
}

TEST(RunIsolated, AnAllocationPastTheCapFailsInsteadOfGrowing) {
    // 2 GiB against a 256 MB cap. Without the cap the machine would give it (this test then
    // fails: tried).
    const Status big = RunIsolated("check", Limits(20.0, size_t{256} << 20), [] {
        const size_t n = size_t{2} << 30;
        char* volatile block = new char[n];  // volatile: the allocation cannot be elided
        std::memset(block, 1, n);
        delete[] block;
        return Status::Ok();
    });
    EXPECT_EQ(big.code(), ErrorCode::kOutOfRange) << big.message();
    EXPECT_NE(big.message().find("check needs more memory than allowed"), std::string::npos);
    // Within the cap the same work runs.
    const Status small = RunIsolated("check", Limits(20.0, size_t{256} << 20), [] {
        char* volatile block = new char[size_t{64} << 20];
        std::memset(block, 1, size_t{64} << 20);
        delete[] block;
        return Status::Ok();
    });
    EXPECT_TRUE(small.ok()) << small.message();
}

TEST(RunIsolated, AnExceptionIsAnInternalError) {
    const Status thrown =
        RunIsolated("check", Limits(10.0), []() -> Status { throw std::runtime_error("boom"); });
    EXPECT_EQ(thrown.code(), ErrorCode::kInternal);
    EXPECT_EQ(thrown.message(), "check failed: unexpected exception: boom");
}

}  // namespace
}  // namespace sonarmap
