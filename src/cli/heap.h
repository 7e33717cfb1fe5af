/*
 * cli/heap.h: the heap of a command that makes one run and exits.
 *
 * On this kind of virtual machine a first-touched page costs some 8 us
 * (`morpho bench process` measures it each run: the "touch" column), and a
 * simulate of the Fig. 4 array touches about 290 pages beyond what any
 * process does: the trace of the recorded cycle, the result's tables, the
 * analyser's rows.  One transparent huge page (2 MB) costs about what 12
 * small pages do here.  So before its run a one-run command asks glibc to
 * take buffers of up to MO_HEAP_MMAP_MAX from the heap rather than from
 * mmaps of their own, grows the heap once by MO_HEAP_TOP_PAD, and asks the
 * kernel for huge pages over the 2 MB-aligned part of it (madvise: the
 * kernel's "madvise" mode for transparent huge pages, as on this machine;
 * in "always" mode the advice changes nothing, in "never" it is ignored).
 * Where the kernel or the C library offers none of this, nothing changes.
 * The library never does this: its callers own their process.
 */
#ifndef MORPHO_CLI_HEAP_H
#define MORPHO_CLI_HEAP_H

/** Buffers up to this size come from the heap (glibc's M_MMAP_THRESHOLD; its default is 128 KiB). */
#define MO_HEAP_MMAP_MAX (64 << 20)

/** The heap's first growth, bytes: room for two 2 MB-aligned huge pages wherever it starts. */
#define MO_HEAP_TOP_PAD (6 << 20)

/** The size of a transparent huge page on x86-64 and arm64 with 4 KiB pages. */
#define MO_HEAP_HUGE_PAGE (2 << 20)

/** Set up the heap for one run (best effort: a refusal leaves the usual heap). */
void mo_cli_heap_for_one_run(void);

#endif
