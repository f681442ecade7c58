/* test_master_protocol.cpp -- the host's tables of the node's codes come from
 * the generated header (firmware/od/jaco2_od.py -> build/gen/jaco2_od_host.hpp):
 * EMCY classes, texts, unknown codes, SDO abort texts, error register bits. */
#include "unit.h"

#include "canopen/protocol.h"

#include <cstring>
#include <set>

using namespace jaco2::canopen;
namespace od = jaco2::od;

START_TEST(emcy_classes_from_the_generated_table)
{
    /* A finger stalled on an object is a limit, not a fault. */
    ck_assert(emcy_class(0x2312) == EmcyClass::limit);
    ck_assert(!emcy_is_fault(0x2312));
    ck_assert(emcy_class(0x2311) == EmcyClass::limit);
    ck_assert(emcy_class(0x8612) == EmcyClass::limit);
    ck_assert(emcy_class(0x8613) == EmcyClass::limit);   /* sag past a limit */
    ck_assert(emcy_class(0x4210) == EmcyClass::limit);
    ck_assert(emcy_class(0x0000) == EmcyClass::limit);
    /* The drive faults. */
    ck_assert(emcy_class(0x2310) == EmcyClass::fault);
    ck_assert(emcy_class(0x4310) == EmcyClass::fault);
    ck_assert(emcy_class(0x7300) == EmcyClass::fault);
    ck_assert(emcy_is_fault(0x7300));
    /* Communication events: the drive stops and holds. */
    ck_assert(emcy_class(0x8130) == EmcyClass::comm);
    ck_assert(emcy_class(0x8A00) == EmcyClass::comm);
    ck_assert(emcy_class(0x8611) == EmcyClass::comm);    /* following error: it holds */
    ck_assert(emcy_class(0x8250) == EmcyClass::comm);
    ck_assert(!emcy_is_fault(0x8130));
    ck_assert(!emcy_is_fault(0x8A00));
}
END_TEST

START_TEST(an_unknown_code_is_unknown_and_not_a_fault)
{
    ck_assert(emcy_class(0x1234) == EmcyClass::unknown);
    ck_assert(!emcy_is_fault(0x1234));
    ck_assert_str_eq(emcy_code_text(0x1234), "unknown EMCY code");
    ck_assert(emcy_class(0xFF01) == EmcyClass::unknown);
    ck_assert(!emcy_is_fault(0xFF01));
    ck_assert_str_eq(emcy_class_text(EmcyClass::unknown), "unknown");
    ck_assert_str_eq(emcy_class_text(emcy_class(0x2312)), "limit");
    ck_assert_str_eq(emcy_class_text(emcy_class(0x7300)), "fault");
    ck_assert_str_eq(emcy_class_text(emcy_class(0x8130)), "comm");
}
END_TEST

START_TEST(every_generated_code_has_a_class_and_a_text)
{
    ck_assert_uint_eq(od::kNEmcyCodes, sizeof od::kEmcyCodes / sizeof od::kEmcyCodes[0]);
    std::set<uint16_t> seen;
    size_t faults = 0;
    for (const auto &e : od::kEmcyCodes) {
        ck_assert(seen.insert(e.code).second);   /* each code once */
        ck_assert(emcy_class(e.code) == e.cls);
        ck_assert(e.cls != EmcyClass::unknown);
        ck_assert_str_eq(emcy_code_text(e.code), e.text);
        ck_assert_uint_gt(std::strlen(e.text), 0);
        if (emcy_is_fault(e.code)) faults++;
    }
    ck_assert_uint_eq(faults, 4);   /* generic, over-current, over-temp, sensor */
    ck_assert_str_eq(emcy_code_text(0x8612), "Reference limit (software position limit)");
    ck_assert_uint_eq(od::emcy::cmd_timeout, 0x8A00);
}
END_TEST

START_TEST(abort_table_and_error_register_from_the_source)
{
    std::set<uint32_t> seen;
    size_t node = 0;
    for (const auto &a : od::kSdoAborts) {
        ck_assert(seen.insert(a.code).second);
        ck_assert_str_eq(sdo_abort_text(a.code), a.text);
        if (a.node_sends) node++;
    }
    ck_assert_uint_eq(node, 21);   /* the CO_SDO_AB_* codes of the firmware */
    ck_assert_uint_eq(abort::value_high, 0x06090031);
    ck_assert_uint_eq(abort::command, 0x05040001);
    ck_assert_str_eq(sdo_abort_text(abort::out_of_memory), "Out of memory");
    ck_assert_str_eq(sdo_abort_text(0x12345678), "Unknown abort code");
    char buf[96];
    error_register_text(0x11, buf, sizeof buf);
    ck_assert_str_eq(buf, "generic communication");
    error_register_text(0xA0, buf, sizeof buf);
    ck_assert_str_eq(buf, "device-profile manufacturer");
    error_register_text(0, buf, sizeof buf);
    ck_assert_str_eq(buf, "none");
    ck_assert_uint_eq(od::kCmdTimeoutMaxMs, 60000);
}
END_TEST

static Suite *master_protocol_suite(void)
{
    Suite *s = suite_create("master_protocol");
    TCase *tc = tcase_create("codes");
    tcase_add_test(tc, emcy_classes_from_the_generated_table);
    tcase_add_test(tc, an_unknown_code_is_unknown_and_not_a_fault);
    tcase_add_test(tc, every_generated_code_has_a_class_and_a_text);
    tcase_add_test(tc, abort_table_and_error_register_from_the_source);
    suite_add_tcase(s, tc);
    return s;
}

UNIT_MAIN(master_protocol_suite)
