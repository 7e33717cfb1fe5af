/* cli/heap.c: the heap of a one-run command (see cli/heap.h). */
#define _GNU_SOURCE
#include "cli/heap.h"

#include <stdint.h>
#include <stdlib.h>

#if defined(__linux__) && defined(__GLIBC__)
#include <malloc.h>
#include <sys/mman.h>
#include <unistd.h>
#endif

#if defined(__linux__) && defined(__GLIBC__) && defined(MADV_HUGEPAGE)
/* Bytes the spacer leaves before the first huge page for the next chunk's header. */
#define SPACER_SLACK 64

/* Fills the heap up to its first 2 MB boundary, so that the run's buffers start on huge pages; it is
 * never touched (so it costs no page) and lives as long as the process (this keeps it reachable). */
static void *spacer;

static uintptr_t huge_align_up(uintptr_t p) {
  uintptr_t mask = (uintptr_t)MO_HEAP_HUGE_PAGE - 1;
  return (p + mask) & ~mask;
}

/* The 2 MB-aligned part of [from, to), as huge pages where the kernel has them; 1 if it took them. */
static int advise_huge(uintptr_t from, uintptr_t to) {
  uintptr_t a = huge_align_up(from), b = to & ~((uintptr_t)MO_HEAP_HUGE_PAGE - 1);
  return b > a && madvise((void *)a, b - a, MADV_HUGEPAGE) == 0; /* refused: small pages, as before */
}

void mo_cli_heap_for_one_run(void) {
  if (spacer || !mallopt(M_MMAP_THRESHOLD, MO_HEAP_MMAP_MAX) || !mallopt(M_TOP_PAD, MO_HEAP_TOP_PAD)) return;
  char *first = malloc(1); /* grows the heap by the pad */
  void *top = sbrk(0);
  if (first && top != (void *)-1 && advise_huge((uintptr_t)first, (uintptr_t)top)) {
    size_t gap = (size_t)(huge_align_up((uintptr_t)first) - (uintptr_t)first);
    if (gap > 2 * SPACER_SLACK) spacer = malloc(gap - SPACER_SLACK);
  }
  free(first);
}
#else
void mo_cli_heap_for_one_run(void) {}
#endif
