/* design/journal.c: the append-only task journal (see design/journal.h). */
#include "design/journal.h"

#include <errno.h>
#include <fcntl.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "base/clock.h"
#include "base/fsutil.h"
#include "base/strbuf.h"
#include "morpho/version.h"

/* Sync after this many lines or seconds, whichever first: one fsync costs
 * 1-20 ms on a disk or a VM's virtual disk, so once per JOURNAL_SYNC_S keeps
 * it well under 1 % of a run; the line bound caps what a power cut loses
 * when tasks are very short. */
#define JOURNAL_SYNC_TASKS 4096
#define JOURNAL_SYNC_S 2.0
/* Largest journal read back (10^6 tasks of a few kB each fit). */
#define JOURNAL_MAX_BYTES (1L << 36)
#define JOURNAL_FORMAT 1

typedef struct jrec {
  long id;
  long line; /* line number, for a stable order among duplicates */
  const char *rec;
} jrec;

struct mo_journal {
  int fd;
  char path[4096];
  char *text;   /* the journal read back, lines cut in place */
  jrec *rec;    /* its tasks, by id */
  long nrec;
  int dropped;  /* a damaged last line was dropped */
  long unsynced;
  double last_sync;
  double io_s;
  mo_strbuf line;
};

uint64_t mo_fnv64(uint64_t h, const void *data, size_t len) {
  const unsigned char *p = data;
  for (size_t i = 0; i < len; ++i) {
    h ^= p[i];
    h *= 0x100000001b3ULL;
  }
  return h;
}

static uint32_t fnv32(const char *p, size_t len) {
  uint32_t h = 0x811c9dc5u;
  for (size_t i = 0; i < len; ++i) {
    h ^= (unsigned char)p[i];
    h *= 0x01000193u;
  }
  return h;
}

static void header_text(char *buf, size_t len, const char *kind, uint64_t sum) {
  snprintf(buf, len, "morpho-journal %d kind=%s morpho=%s scene=%016llx", JOURNAL_FORMAT, kind, MORPHO_VERSION_STRING,
           (unsigned long long)sum);
}

static int cmp_rec(const void *a, const void *b) {
  const jrec *x = a, *y = b;
  if (x->id != y->id) return x->id < y->id ? -1 : 1;
  return x->line < y->line ? -1 : x->line > y->line;
}

/* Say which part of a foreign header differs. */
static int refuse_header(const char *path, const char *have, const char *want, mo_error *err) {
  int fmt = 0;
  char kind[32] = "?", ver[32] = "?", sum[32] = "?", wkind[32] = "?", wver[32] = "?", wsum[32] = "?";
  sscanf(have, "morpho-journal %d kind=%31s morpho=%31s scene=%31s", &fmt, kind, ver, sum);
  sscanf(want, "morpho-journal %*d kind=%31s morpho=%31s scene=%31s", wkind, wver, wsum);
  if (strncmp(have, "morpho-journal ", 15) != 0 || fmt != JOURNAL_FORMAT)
    return mo_fail(err, MO_EARG, "%s:1:1: not a morpho journal of format %d, expected the journal this command writes",
                   path, JOURNAL_FORMAT);
  if (strcmp(kind, wkind))
    return mo_fail(err, MO_EARG, "%s:1:1: the journal is of a %s run, expected one of morpho %s", path, kind, wkind);
  if (strcmp(ver, wver))
    return mo_fail(err, MO_EARG, "%s:1:1: the journal was written by morpho %s, expected morpho %s (this version); "
                   "run without --resume to start again", path, ver, wver);
  return mo_fail(err, MO_EARG, "%s:1:1: the journal is of another scene or other settings (checksum %s, this run %s), "
                 "expected the journal of this scene and settings; run without --resume to start again", path, sum, wsum);
}

/* Check one task line (cut in place at its checksum); 0 if intact. */
static int parse_line(char *line, size_t len, jrec *r) {
  char *hash = NULL;
  for (size_t i = len; i-- > 0;)
    if (line[i] == '#') {
      hash = line + i;
      break;
    }
  if (!hash || hash == line || hash[-1] != ' ') return -1;
  char *end = NULL;
  unsigned long crc = strtoul(hash + 1, &end, 16);
  if (end != line + len || end == hash + 1) return -1;
  size_t body = (size_t)(hash - 1 - line);
  if (fnv32(line, body) != (uint32_t)crc) return -1;
  line[body] = '\0';
  long id = strtol(line, &end, 10);
  if (end == line || *end != ' ' || id < 0) return -1;
  r->id = id;
  r->rec = end + 1;
  return 0;
}

/* Read the tasks back; *good is the length of the intact part. */
static int replay(mo_journal *J, size_t n, const char *want, size_t *good, mo_error *err) {
  char *nl = memchr(J->text, '\n', n);
  if (!nl || (size_t)(nl - J->text) != strlen(want) || memcmp(J->text, want, strlen(want)) != 0) {
    if (nl) *nl = '\0';
    return refuse_header(J->path, J->text, want, err);
  }
  size_t pos = (size_t)(nl - J->text) + 1;
  *good = pos;
  long lines = 0;
  for (char *p = J->text + pos; p < J->text + n; ++lines) {
    nl = memchr(p, '\n', (size_t)(J->text + n - p));
    size_t len = nl ? (size_t)(nl - p) : (size_t)(J->text + n - p);
    jrec r;
    r.line = lines;
    int bad = !nl || parse_line(p, len, &r) != 0;
    if (bad) {
      if (nl && nl + 1 < J->text + n)
        return mo_fail(err, MO_EARG, "%s:%ld:1: damaged journal line (checksum mismatch) before intact ones, "
                       "expected an unedited journal; run without --resume to start again", J->path, lines + 2);
      J->dropped = 1;
      break;
    }
    J->rec[J->nrec++] = r;
    p = nl + 1;
    *good = (size_t)(p - J->text);
  }
  qsort(J->rec, (size_t)J->nrec, sizeof *J->rec, cmp_rec);
  return MO_OK;
}

static int write_all(mo_journal *J, const char *p, size_t n, mo_error *err) {
  double t0 = mo_now_s();
  while (n > 0) {
    ssize_t w = write(J->fd, p, n);
    if (w < 0 && errno == EINTR) continue;
    if (w < 0) return mo_fail(err, MO_EIO, "%s: cannot write the journal: %s", J->path, strerror(errno));
    p += w;
    n -= (size_t)w;
  }
  J->io_s += mo_now_s() - t0;
  return MO_OK;
}

static int sync_now(mo_journal *J, mo_error *err) {
  double t0 = mo_now_s();
  int rc = fsync(J->fd);
  J->last_sync = mo_now_s();
  J->io_s += J->last_sync - t0;
  J->unsynced = 0;
  if (rc != 0) return mo_fail(err, MO_EIO, "%s: cannot sync the journal: %s", J->path, strerror(errno));
  return MO_OK;
}

/* Read an existing journal for --resume; *exists = 0 if there is none. */
static int open_existing(mo_journal *J, const char *want, int *exists, mo_error *err) {
  *exists = mo_is_file(J->path);
  if (!*exists) return MO_OK;
  size_t n = 0;
  int st = mo_read_file(J->path, JOURNAL_MAX_BYTES, "journal", MO_EARG, &J->text, &n, err);
  if (st != MO_OK) return st;
  long lines = 1;
  for (size_t i = 0; i < n; ++i) lines += J->text[i] == '\n';
  J->rec = malloc((size_t)lines * sizeof *J->rec);
  if (!J->rec) return mo_fail(err, MO_ENOMEM, "out of memory");
  size_t good = 0;
  if ((st = replay(J, n, want, &good, err)) != MO_OK) return st;
  J->fd = open(J->path, O_WRONLY | O_APPEND | O_CLOEXEC);
  if (J->fd < 0) return mo_fail(err, MO_EIO, "%s: cannot open the journal: %s", J->path, strerror(errno));
  if (good < n && ftruncate(J->fd, (off_t)good) != 0)
    return mo_fail(err, MO_EIO, "%s: cannot cut the damaged last line: %s", J->path, strerror(errno));
  return MO_OK;
}

int mo_journal_open(mo_journal **out, const char *path, const char *kind, uint64_t sum, long ntask, int resume,
                    mo_error *err) {
  (void)ntask;
  *out = NULL;
  mo_journal *J = calloc(1, sizeof *J);
  if (!J) return mo_fail(err, MO_ENOMEM, "out of memory");
  J->fd = -1;
  snprintf(J->path, sizeof J->path, "%s", path);
  char want[256];
  header_text(want, sizeof want, kind, sum);
  int exists = 0, st = resume ? open_existing(J, want, &exists, err) : MO_OK;
  if (st == MO_OK && !exists) {
    J->fd = open(path, O_WRONLY | O_CREAT | O_TRUNC | O_APPEND | O_CLOEXEC, 0644);
    if (J->fd < 0) st = mo_fail(err, MO_EIO, "%s: cannot create the journal: %s", path, strerror(errno));
    size_t hl = strlen(want);
    want[hl] = '\n';
    if (st == MO_OK) st = write_all(J, want, hl + 1, err);
    if (st == MO_OK) st = sync_now(J, err);
  }
  if (st != MO_OK) {
    mo_journal_close(J, NULL);
    return st;
  }
  J->last_sync = mo_now_s();
  *out = J;
  return MO_OK;
}

const char *mo_journal_find(const mo_journal *J, long id) {
  if (!J) return NULL;
  long lo = 0, hi = J->nrec;
  while (lo < hi) { /* first record with this id */
    long mid = lo + (hi - lo) / 2;
    if (J->rec[mid].id < id) lo = mid + 1;
    else hi = mid;
  }
  return lo < J->nrec && J->rec[lo].id == id ? J->rec[lo].rec : NULL;
}

long mo_journal_replayed(const mo_journal *J) { return J ? J->nrec : 0; }

int mo_journal_dropped_tail(const mo_journal *J) { return J ? J->dropped : 0; }

double mo_journal_io_s(const mo_journal *J) { return J ? J->io_s : 0.0; }

int mo_journal_append(mo_journal *J, long id, const char *record, size_t len, mo_error *err) {
  J->line.n = 0;
  mo_sb_printf(&J->line, "%ld %.*s", id, (int)len, record);
  if (J->line.oom) return mo_fail(err, MO_ENOMEM, "out of memory");
  uint32_t crc = fnv32(J->line.s, J->line.n);
  mo_sb_printf(&J->line, " #%08x\n", (unsigned)crc);
  if (J->line.oom) return mo_fail(err, MO_ENOMEM, "out of memory");
  int st = write_all(J, J->line.s, J->line.n, err);
  if (st != MO_OK) return st;
  if (++J->unsynced >= JOURNAL_SYNC_TASKS || mo_now_s() - J->last_sync >= JOURNAL_SYNC_S) return sync_now(J, err);
  return MO_OK;
}

int mo_journal_close(mo_journal *J, mo_error *err) {
  if (!J) return MO_OK;
  int st = MO_OK;
  if (J->fd >= 0) {
    if (J->unsynced > 0) st = sync_now(J, err);
    close(J->fd);
  }
  free(J->text);
  free(J->rec);
  mo_sb_free(&J->line);
  free(J);
  return st;
}
