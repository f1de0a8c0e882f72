// libFuzzer target: the archive reader (orchestrator/store/archive.cpp) and the import behind it.
// An archive ends in a SHA-256 of its bytes and holds xz-compressed JSON, so a mutated archive is
// refused by its checksum long before its content is read; the first input byte chooses what the
// rest is:
//   even: an archive's bytes as they come (the container: header, sizes, checksum, xz), the
//         checksum made right first when the input is long enough to have one, so that
//         mutations of the header and of the xz stream get past it;
//   odd:  an archive's content (its JSON text), packed into a well-formed archive (as
//         pack_archive does, with xz's fastest preset: preset 6 sets up a 94 MiB encoder per
//         input), so the checks of the rows and the merge itself are what is fuzzed.
// Besides the sanitizers' checks it asserts what a read promises: a refusal is an ArchiveError
// with a message (and, when invalid, the field it names); an accepted archive imports into a
// store that then passes PRAGMA integrity_check, whose every study id is one the API addresses
// and whose every stored point's settings and spec read back; a refused one leaves the store as
// it was. Built and run by tests/fuzz/run_archive_fuzz.sh.
#include <lzma.h>
#include <openssl/evp.h>
#include <sqlite3.h>
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>

#include "orchestrator/spec/point_json.hpp"
#include "orchestrator/spec/spec.hpp"
#include "orchestrator/store/archive.hpp"
#include "orchestrator/store/store.hpp"

using namespace wetsweep;

namespace {
void check(bool ok, const char* what) {
    if (!ok) {
        std::fprintf(stderr, "archive_fuzz: invariant violated: %s\n", what);
        std::abort();
    }
}

std::string text_of(sqlite3* db, const char* sql) {
    sqlite3_stmt* st = nullptr;
    sqlite3_prepare_v2(db, sql, -1, &st, nullptr);
    std::string out;
    if (sqlite3_step(st) == SQLITE_ROW && sqlite3_column_text(st, 0))
        out = reinterpret_cast<const char*>(sqlite3_column_text(st, 0));
    sqlite3_finalize(st);
    return out;
}

// What the store holds, in brief: a refused import must change none of it.
std::string counts(Store& s) {
    return text_of(s.connection(),
                   "SELECT (SELECT count(*) FROM studies) || '/' || (SELECT count(*) FROM points) || '/' || "
                   "(SELECT count(*) FROM runs) || '/' || (SELECT count(*) FROM point_runs) || '/' || "
                   "(SELECT count(*) FROM events)");
}

void put_le(std::string& out, std::uint64_t v, int bytes) {
    for (int i = 0; i < bytes; ++i) out.push_back(static_cast<char>((v >> (8 * i)) & 0xff));
}

std::string sha256(const std::string& b) {
    unsigned char md[EVP_MAX_MD_SIZE];
    unsigned int len = 0;
    EVP_Digest(b.data(), b.size(), md, &len, EVP_sha256(), nullptr);
    return std::string(reinterpret_cast<const char*>(md), len);
}

// The container of orchestrator/README.md ("Archives") around a content, format 1.
std::string pack_fast(const std::string& payload) {
    std::string xz(lzma_stream_buffer_bound(payload.size()), '\0');
    std::size_t n = 0;
    lzma_easy_buffer_encode(0, LZMA_CHECK_CRC64, nullptr, reinterpret_cast<const std::uint8_t*>(payload.data()),
                            payload.size(), reinterpret_cast<std::uint8_t*>(&xz[0]), &n, xz.size());
    xz.resize(n);
    const std::string who = "archive_fuzz";
    std::string out("\x89WSWPARC\r\n\x1a\n", 12);
    put_le(out, 1, 4);
    put_le(out, who.size(), 2);
    out += who;
    put_le(out, payload.size(), 8);
    put_le(out, xz.size(), 8);
    out += xz;
    return out + sha256(out);
}

// One store per process, started again now and then so that it stays small.
std::string store_path() {
    static const std::string p = "/tmp/wetsweep-archive-fuzz-" + std::to_string(::getpid()) + ".db";
    return p;
}
void remove_store() {
    for (const char* ext : {"", "-wal", "-shm"}) std::remove((store_path() + ext).c_str());
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    if (size == 0) return 0;
    std::string bytes(reinterpret_cast<const char*>(data) + 1, size - 1);
    if (data[0] & 1) bytes = pack_fast(bytes);
    else if (bytes.size() >= 34 + 32) bytes.replace(bytes.size() - 32, 32, sha256(bytes.substr(0, bytes.size() - 32)));
    ArchiveLimits limits;
    limits.max_payload = 16u << 20;  // keeps each input cheap; the checks are the same at 128 MiB
    std::unique_ptr<CheckedArchive> archive;
    try {
        archive = std::make_unique<CheckedArchive>(check_archive(bytes, limits));
    } catch (const ArchiveError& e) {
        check(std::string(e.what()).size() > 0, "a refusal says why");
        check(e.kind != ArchiveError::Kind::invalid || !e.field.empty(), "an invalid archive names its field");
        return 0;
    }
    // One store kept open (a store is opened, checked and migrated at each open), without
    // fsync (a crash of the fuzzer loses nothing of value), started again every 200 imports.
    static std::unique_ptr<Store> store;
    static int imports = 0;
    if (imports++ % 200 == 0) {
        store.reset();
        remove_store();
        store = std::make_unique<Store>(store_path());
        sqlite3_exec(store->connection(), "PRAGMA synchronous=OFF", nullptr, nullptr, nullptr);
    }
    Store& s = *store;
    const std::string before = counts(s);
    try {
        import_archive(s, *archive);
    } catch (const ArchiveError& e) {
        check(e.kind == ArchiveError::Kind::conflict || e.kind == ArchiveError::Kind::needs_base ||
                  e.kind == ArchiveError::Kind::damaged,
              "only the store's state (or a row SQLite refuses) refuses a checked archive");
        check(counts(s) == before, "a refused import leaves the store as it was");
        return 0;
    }
    check(text_of(s.connection(), "PRAGMA integrity_check") == "ok", "integrity_check ok");
    check(text_of(s.connection(), "SELECT count(*) FROM studies WHERE id < 1 OR id > 9007199254740992") == "0",
          "every study id addressable");
    for (const StudyRow& st : s.studies()) {
        SpecLimits any;
        any.max_points = 1000000;  // an archive may hold a grid above a daemon's limit, as many points as it has
        check(parse_spec_text(st.spec_json, any).errors.empty(), "every stored spec is valid");
        for (const PointRow& p : s.points(st.id)) {
            try {
                (void)point_spec_from_json(p.point_json);
            } catch (const std::exception&) {
                check(false, "every stored point's settings read back");
            }
        }
    }
    return 0;
}
