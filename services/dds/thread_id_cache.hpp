#pragma once
// The thread id that Fast DDS 2.9 asks the kernel for once per sample taken.
//
// Debian's libfastrtps 2.9 is built with its assertions on, and one of them,
// WriterProxy::available_changes_max() (called by DataReader::take for every sample, through
// StatefulReader::begin_sample_access_nts), compares the reader mutex's owner with
// syscall(SYS_gettid): a system call per sample taken. On a virtual machine a system call
// costs microseconds (5.4 us measured on the 2-core CI machine); for the recorder of a lab,
// which takes every loop sample of every rig, that was about a third of its CPU time
// (docs/many-rigs.md).
//
// thread_id_cache.cpp defines syscall() in every program linked with flexarm_dds, which
// Fast DDS's calls bind to (the executable's definition comes first): SYS_gettid is answered
// from a per-thread cache (reset in a forked child), every other number goes on to the C
// library's syscall() unchanged. A thread's id never changes while it lives, so the answer is
// the kernel's.
namespace flexarm::dds {

// True when syscall() of this process is thread_id_cache.cpp's. Referenced by DdsParticipant
// so that the definition is linked into every program that uses flexarm_dds.
bool thread_id_cache_installed() noexcept;

}  // namespace flexarm::dds
