// Compiled into every executable of a DOZER_SANITIZE build that links Fast DDS
// (dozer_sanitizer_fastdds_options in Dozer.cmake), and into no other.
//
// Debian's Fast DDS 2.9.1 frees each RTPSWriter's and RTPSReader's statistics members
// (StatisticsWriterAncillary / StatisticsReaderAncillary, allocated with `new` in the
// StatisticsWriterImpl / StatisticsReaderImpl constructors) through a
// std::unique_ptr<StatisticsAncillary>, a base without a virtual destructor: a sized
// `operator delete` with the base's size. AddressSanitizer's new-delete-type-mismatch check sees
// the wrong size and aborts, at the destruction of every writer and reader, so at every
// participant's teardown. The library is not ours and is not instrumented; GCC 12's libasan does
// not consult suppression files for this report (tried: interceptor_via_lib and
// interceptor_via_fun do not match), and the allocation is unconditional in a statistics build,
// so no runtime setting of Fast DDS avoids it. The one switch left is ASan's own,
// new_delete_type_mismatch=0, for the processes that contain Fast DDS. Every other ASan check
// (heap/stack/global overflows, use after free/return/scope, double free, alloc/dealloc
// mismatch, leaks) stays on in them, and the check stays on in every process without Fast DDS.
// Upstream: eProsima/Fast-DDS #4448, backported as #4457-#4460 ("[20511] Add missing
// virtual destructor for StatisticsAncillary", 2024); docs/testing.md, "Sanitizers".
// ASAN_OPTIONS from the environment still applies on top (it is parsed after these defaults).

extern "C" const char* __asan_default_options();  // NOLINT(bugprone-reserved-identifier)

extern "C" const char* __asan_default_options() {
  return "new_delete_type_mismatch=0";
}
