// Linked into the binaries that join DDS (ace-controller, ace-tool). Debian's Fast DDS 2.9.1
// deletes its statistics readers (eprosima::fastdds::statistics::StatisticsReaderImpl, 64 bytes)
// through RTPSReader with the sized delete of a 56-byte type, inside libfastrtps when a
// participant is torn down. AddressSanitizer reports that as new-delete-type-mismatch and aborts;
// the library is not ours to fix, so under ASan these two binaries turn that one check off. The
// test binaries keep it, so our own code is still checked (docs/building.md).
#if defined(__SANITIZE_ADDRESS__)
extern "C" const char* __asan_default_options() { return "new_delete_type_mismatch=0"; }
#endif
