// Walks the whole method table: every entry encodes, decodes and disassembles with its fields
// preserved, for every register of array methods.
#include <map>
#include <random>
#include <set>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "cmdbuf/args.h"
#include "cmdbuf/decoder.h"
#include "cmdbuf/disasm.h"
#include "cmdbuf/method.h"
#include "cmdbuf/writer.h"

using namespace cmdbuf;

namespace {

struct Collect : DecoderVisitor {
    std::vector<MethodCall> calls;
    size_t unknown = 0;
    bool onMethod(size_t, const MethodCall& c) {
        calls.push_back(c);
        return true;
    }
    bool onUnknownMethod(size_t, uint32_t, uint32_t) {
        ++unknown;
        return true;
    }
};

// The typed args view of every method: unpack(raw).pack() == raw for words inside the fields.
using RoundTrip = uint32_t (*)(uint32_t);
const std::map<Method, RoundTrip>& typedRoundTrips() {
    static const std::map<Method, RoundTrip> m = {
#define CF_FIELD(name, hi, lo, Kind, Table)
#define CF_METHOD(NAME, offset, count, stride, FIELDS) \
    {Method::NAME, [](uint32_t w) { return args::NAME::unpack(w).pack(); }},
#include "cmdbuf/methods.inc"
#undef CF_METHOD
#undef CF_FIELD
    };
    return m;
}

}  // namespace

TEST(MethodTable, NamesAreUniqueAndFollowTheirClass) {
    std::set<std::string> names;
    for (const MethodInfo& m : allMethods()) {
        EXPECT_TRUE(names.insert(m.name).second) << m.name;
        const std::string n = m.name;
        const uint32_t subch = m.offset >> 13;
        if (n.starts_with("NV406E_")) {
            EXPECT_LT(m.offset, 0x100u) << n;
        } else if (n.starts_with("NV4097_")) {
            EXPECT_EQ(subch, 0u) << n;
        } else if (n.starts_with("NV3062_")) {
            EXPECT_EQ(subch, 3u) << n;
        } else if (n.starts_with("NV3089_")) {
            EXPECT_EQ(subch, 6u) << n;
        } else {
            ADD_FAILURE() << "unexpected class prefix: " << n;
        }
        EXPECT_FALSE(m.fields.empty()) << n;
        EXPECT_NE(m.fieldMask, 0u) << n;
    }
    EXPECT_EQ(names.size(), kMethodCount);
}

TEST(MethodTable, EveryRegisterLooksUpToItsMethod) {
    for (size_t i = 0; i < kMethodCount; ++i) {
        const MethodInfo& m = allMethods()[i];
        for (uint32_t r = 0; r < m.count; ++r) {
            const RegisterRef ref = lookupRegister(m.address(r));
            ASSERT_TRUE(ref.valid()) << m.name << "[" << r << "]";
            EXPECT_EQ(static_cast<size_t>(ref.id()), i) << m.name;
            EXPECT_EQ(ref.index, r) << m.name;
        }
    }
}

TEST(MethodTable, EnumFieldsNameKnownTables) {
    for (const MethodInfo& m : allMethods()) {
        for (const FieldInfo& f : m.fields) {
            const bool isEnum = f.kind == FieldKind::Enum || f.kind == FieldKind::EnumBare;
            EXPECT_EQ(isEnum, std::string(f.enumTable) != "None") << m.name << "." << f.name;
            if (!isEnum) continue;
            bool any = false;  // at least one value of the table must resolve
            for (uint32_t v : {0u, 1u, 2u, 3u, 4u, 5u, 0x200u, 0x1E00u, 0x8006u, 0x404u, 0x900u, 0x1B02u, 0x1D01u,
                               0xFEED0000u, 0x313371C3u})
                any |= enumName(f.enumTable, v) != nullptr;
            EXPECT_TRUE(any) << m.name << "." << f.name << " names table " << f.enumTable;
        }
    }
}

// The round trip the design asks for: encode -> decode -> disassemble, fields preserved.
TEST(MethodTable, EveryEntryRoundTrips) {
    std::mt19937 rng(1234);
    const auto& typed = typedRoundTrips();
    ASSERT_EQ(typed.size(), kMethodCount);
    for (size_t i = 0; i < kMethodCount; ++i) {
        const auto id = static_cast<Method>(i);
        const MethodInfo& m = methodInfo(id);
        for (uint32_t r = 0; r < m.count; ++r) {
            for (int trial = 0; trial < 4; ++trial) {
                const uint32_t raw = trial == 0 ? 0u : (rng() & m.fieldMask);
                SCOPED_TRACE(registerName(id, r) + " raw=" + std::to_string(raw));

                EXPECT_EQ(typed.at(id)(raw), raw) << "typed args lose bits";

                std::vector<uint32_t> buf(2);
                CommandWriter w(buf);
                ASSERT_TRUE(w.putRaw(id, r, raw));
                ASSERT_EQ(w.size(), 2u);

                Collect c;
                ASSERT_EQ(decodePacket(w.written(), c), 2u);
                ASSERT_EQ(c.calls.size(), 1u);
                EXPECT_EQ(c.unknown, 0u);
                EXPECT_EQ(c.calls[0].method, id);
                EXPECT_EQ(c.calls[0].index, r);
                EXPECT_EQ(c.calls[0].value, raw);

                const std::string text = disassemble(w.written());
                EXPECT_NE(text.find(registerName(id, r) + " "), std::string::npos) << text;
                EXPECT_EQ(text.find("!!"), std::string::npos) << text;
                EXPECT_EQ(text.find("unknown_bits"), std::string::npos) << text;
                if (m.fields.size() > 1) {
                    for (const FieldInfo& f : m.fields) {
                        if (f.kind == FieldKind::EnumBare) continue;
                        EXPECT_NE(text.find(std::string(f.name) + "="), std::string::npos) << text;
                    }
                }
            }
        }
    }
}

TEST(MethodTable, BitsOutsideFieldsAreShown) {
    // SET_DEPTH_BOUNDS_TEST_ENABLE has only bit 0.
    EXPECT_EQ(formatFields(Method::NV4097_SET_DEPTH_BOUNDS_TEST_ENABLE, 0x11), "true unknown_bits=0x10");
}
