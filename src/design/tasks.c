/*
 * design/tasks.c: the batch executor on one rank (see design/tasks.h): the
 * journal replay, the worker threads fed through a queue, the records,
 * and the single-rank stand-ins for design/mpi.c when MPI is not built.
 */
#include "design/tasks.h"

#include <errno.h>
#include <jansson.h>
#include <math.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "base/clock.h"
#include "base/fsutil.h"
#include "base/jsonpath.h"
#include "design/problem.h"

/* Seconds between progress calls of the waiting thread. */
#define PROGRESS_S 0.2

long mo_tasks_id(const mo_tasks *b, int k) { return b->id ? b->id[k] : b->base + k; }

/* ---- the worker threads ---------------------------------------------------------- */

struct mo_feed {
  const mo_tasks *b;
  pthread_mutex_t lock;
  pthread_cond_t work, finished;
  int *queue;           /* every task is queued at most once: no wrap-around */
  int qhead, qtail;
  mo_feed_done *done;
  int dhead, dtail;
  int running, closed, stop;
  int fail_status, fail_k;
  mo_error fail_err;
  int nthreads, started;
  pthread_t *th;
};

typedef struct feed_worker {
  mo_feed *f;
  int id;
} feed_worker;

/* Keep the failure of the lowest task (worker starts count as task -1). */
static void note_failure(mo_feed *f, int k, int status, const mo_error *err) {
  if (f->fail_status == MO_OK || k < f->fail_k) {
    f->fail_status = status;
    f->fail_k = k;
    f->fail_err = *err;
  }
  f->stop = 1;
}

static void *feed_main(void *arg) {
  feed_worker *w = arg;
  mo_feed *f = w->f;
  const mo_tasks *b = f->b;
  void *ctx = NULL;
  mo_error err = {""};
  int st = b->init ? b->init(b->user, w->id, &ctx, &err) : MO_OK;
  pthread_mutex_lock(&f->lock);
  if (st != MO_OK) note_failure(f, -1, st, &err);
  for (;;) {
    while (f->qhead == f->qtail && !f->closed) pthread_cond_wait(&f->work, &f->lock);
    if (f->qhead == f->qtail) break;
    int k = f->queue[f->qhead++];
    if (f->stop || st != MO_OK) {
      f->done[f->dtail++] = (mo_feed_done){k, MO_FEED_SKIPPED};
      pthread_cond_signal(&f->finished);
      continue;
    }
    f->running++;
    pthread_mutex_unlock(&f->lock);
    int ts = b->run(b->user, ctx, k, &err);
    pthread_mutex_lock(&f->lock);
    f->running--;
    if (ts != MO_OK && ts != MO_EINTERRUPTED) note_failure(f, k, ts, &err);
    f->done[f->dtail++] = (mo_feed_done){k, ts};
    pthread_cond_signal(&f->finished);
  }
  pthread_mutex_unlock(&f->lock);
  if (b->fini) b->fini(b->user, ctx);
  free(w);
  return NULL;
}

int mo_feed_start(mo_feed **out, const mo_tasks *b, mo_error *err) {
  *out = NULL;
  mo_feed *f = calloc(1, sizeof *f);
  int n = b->nthreads < 1 ? 1 : b->nthreads;
  if (n > b->ntask && b->ntask > 0) n = b->ntask;
  size_t cap = (size_t)(b->ntask > 0 ? b->ntask : 1);
  if (f) {
    f->queue = malloc(cap * sizeof *f->queue);
    f->done = malloc(cap * sizeof *f->done);
    f->th = calloc((size_t)n, sizeof *f->th);
  }
  if (!f || !f->queue || !f->done || !f->th) {
    if (f) {
      free(f->queue);
      free(f->done);
      free(f->th);
    }
    free(f);
    return mo_fail(err, MO_ENOMEM, "out of memory");
  }
  f->b = b;
  f->nthreads = n;
  pthread_mutex_init(&f->lock, NULL);
  pthread_cond_init(&f->work, NULL);
  pthread_cond_init(&f->finished, NULL);
  for (int i = 0; i < n; ++i) {
    feed_worker *w = malloc(sizeof *w);
    if (w) *w = (feed_worker){f, i};
    if (!w || pthread_create(&f->th[i], NULL, feed_main, w) != 0) {
      free(w);
      break;
    }
    f->started++;
  }
  if (f->started == 0) {
    mo_feed_end(f);
    return mo_fail(err, MO_EINTERNAL, "could not start %d worker threads", n);
  }
  *out = f;
  return MO_OK;
}

void mo_feed_push(mo_feed *f, const int *k, int n) {
  pthread_mutex_lock(&f->lock);
  for (int i = 0; i < n; ++i) f->queue[f->qtail++] = k[i];
  pthread_cond_broadcast(&f->work);
  pthread_mutex_unlock(&f->lock);
}

void mo_feed_close(mo_feed *f) {
  pthread_mutex_lock(&f->lock);
  f->closed = 1;
  pthread_cond_broadcast(&f->work);
  pthread_mutex_unlock(&f->lock);
}

void mo_feed_halt(mo_feed *f) {
  pthread_mutex_lock(&f->lock);
  f->stop = 1;
  pthread_mutex_unlock(&f->lock);
}

int mo_feed_busy(mo_feed *f) {
  pthread_mutex_lock(&f->lock);
  int n = f->qtail - f->qhead + f->running;
  pthread_mutex_unlock(&f->lock);
  return n;
}

int mo_feed_idle(mo_feed *f) {
  pthread_mutex_lock(&f->lock);
  int idle = f->qtail == f->qhead && f->running == 0 && f->dhead == f->dtail;
  pthread_mutex_unlock(&f->lock);
  return idle;
}

int mo_feed_take(mo_feed *f, mo_feed_done *out, int max, double wait_s) {
  pthread_mutex_lock(&f->lock);
  if (f->dhead == f->dtail && wait_s > 0) {
    struct timespec ts;
    clock_gettime(CLOCK_REALTIME, &ts);
    long ns = ts.tv_nsec + (long)(wait_s * 1e9);
    ts.tv_sec += ns / 1000000000L;
    ts.tv_nsec = ns % 1000000000L;
    pthread_cond_timedwait(&f->finished, &f->lock, &ts);
  }
  int n = 0;
  while (n < max && f->dhead < f->dtail) out[n++] = f->done[f->dhead++];
  pthread_mutex_unlock(&f->lock);
  return n;
}

int mo_feed_failure(mo_feed *f, int *k, mo_error *err) {
  pthread_mutex_lock(&f->lock);
  int st = f->fail_status;
  if (st != MO_OK) {
    if (k) *k = f->fail_k;
    if (err) *err = f->fail_err;
  }
  pthread_mutex_unlock(&f->lock);
  return st;
}

void mo_feed_end(mo_feed *f) {
  if (!f) return;
  mo_feed_close(f);
  for (int i = 0; i < f->started; ++i) pthread_join(f->th[i], NULL);
  pthread_mutex_destroy(&f->lock);
  pthread_cond_destroy(&f->work);
  pthread_cond_destroy(&f->finished);
  free(f->queue);
  free(f->done);
  free(f->th);
  free(f);
}

/* ---- one rank ------------------------------------------------------------------- */

/* Read the journaled tasks back into their slots; the others into pending. */
static int replay(const mo_tasks *b, int *pending, int *npending, mo_error *err) {
  *npending = 0;
  for (int k = 0; k < b->ntask; ++k) {
    const char *rec = mo_journal_find(b->journal, mo_tasks_id(b, k));
    if (!rec) pending[(*npending)++] = k;
    else if (b->unpack(b->user, k, rec) != 0)
      return mo_fail(err, MO_EARG, "journal: the record of task %ld is malformed, expected one written by this "
                     "version; run without --resume to start again", mo_tasks_id(b, k));
  }
  return MO_OK;
}

/* Journal a finished task's record. */
static int journal_task(const mo_tasks *b, int k, mo_strbuf *sb, mo_error *err) {
  sb->n = 0;
  if (sb->s) sb->s[0] = '\0';
  b->pack(b->user, k, sb);
  if (sb->oom) return mo_fail(err, MO_ENOMEM, "out of memory");
  return mo_journal_append(b->journal, mo_tasks_id(b, k), mo_sb_str(sb), sb->n, err);
}

/* Every pending task on this process's threads. */
static int run_local(const mo_tasks *b, const int *pending, int npending, mo_error *err) {
  mo_feed *f = NULL;
  int st = mo_feed_start(&f, b, err);
  if (st != MO_OK) return st;
  mo_feed_push(f, pending, npending);
  mo_feed_close(f);
  mo_feed_done d[64];
  mo_strbuf sb = {0};
  double last = mo_now_s();
  for (int left = npending; left > 0;) {
    int n = mo_feed_take(f, d, 64, PROGRESS_S);
    for (int i = 0; i < n; ++i)
      if (d[i].status == MO_OK && b->journal && st == MO_OK && (st = journal_task(b, d[i].k, &sb, err)) != MO_OK)
        mo_feed_halt(f);
    left -= n;
    if (b->progress && mo_now_s() - last >= PROGRESS_S) {
      b->progress(b->user);
      last = mo_now_s();
    }
  }
  mo_sb_free(&sb);
  int k = 0;
  mo_error ferr;
  int fs = mo_feed_failure(f, &k, &ferr);
  mo_feed_end(f);
  if (st == MO_OK && fs != MO_OK) {
    st = fs;
    if (err) *err = ferr;
  }
  if (b->progress) b->progress(b->user);
  return st;
}

int mo_tasks_run(const mo_tasks *b, mo_error *err) {
  int *pending = malloc((size_t)(b->ntask > 0 ? b->ntask : 1) * sizeof *pending);
  int npending = 0;
  int st = pending ? MO_OK : mo_fail(err, MO_ENOMEM, "out of memory");
  if (st == MO_OK && mo_dist_rank() == 0) st = replay(b, pending, &npending, err);
  st = mo_dist_agree(st, err);
  if (st == MO_OK) st = mo_dist_size() > 1 ? mo_dist_run(b, pending, npending, err) : run_local(b, pending, npending, err);
  free(pending);
  return st;
}

/* ---- the journal of a problem -------------------------------------------------------- */

/* h extended by j's canonical text; -1 when out of memory for it (a journal
 * keyed by a hash of less than the problem could be resumed by another). */
static int hash_json(uint64_t *h, const json_t *j) {
  char *text = j ? mo_json_dump(j, JSON_SORT_KEYS | JSON_COMPACT | JSON_REAL_PRECISION(17), 0) : NULL;
  if (j && !text) return -1;
  if (text) *h = mo_fnv64(*h, text, strlen(text));
  free(text);
  *h = mo_fnv64(*h, "\n", 1);
  return 0;
}

int mo_tasks_journal_open(const mo_problem *P, const char *kind, const char *settings, const char *path, int resume,
                          mo_journal **out, mo_error *err) {
  *out = NULL;
  int st = MO_OK;
  if (path && mo_dist_rank() == 0) {
    uint64_t h = MO_FNV64_INIT;
    if (hash_json(&h, P->scene) != 0 || hash_json(&h, P->block) != 0) st = mo_fail(err, MO_ENOMEM, "out of memory");
    h = mo_fnv64(h, settings, strlen(settings));
    char dir[4096];
    snprintf(dir, sizeof dir, "%s", path);
    char *slash = strrchr(dir, '/');
    if (st == MO_OK && slash && slash != dir) {
      *slash = '\0';
      st = mo_mkdirs(dir, err);
    }
    if (st == MO_OK) st = mo_journal_open(out, path, kind, h, 0, resume, err);
  }
  return mo_dist_agree(st, err);
}

/* ---- records ------------------------------------------------------------------------ */

static void sep(mo_strbuf *b) {
  if (b->n) mo_sb_append(b, " ", 1);
}

void mo_rec_int(mo_strbuf *b, long v) {
  sep(b);
  mo_sb_printf(b, "%ld", v);
}

/* v in C99 hex-float notation, exact and read back by strtod; printf's %a
 * took most of a journal line's cost (`morpho bench dist`). */
static size_t hex_double(double v, char *out) {
  static const char hex[] = "0123456789abcdef";
  uint64_t bits;
  memcpy(&bits, &v, sizeof bits);
  char *o = out;
  if (bits >> 63) *o++ = '-';
  int e = (int)((bits >> 52) & 0x7ff);
  uint64_t m = bits & 0xfffffffffffffULL;
  if (e == 0x7ff) {
    memcpy(o, "inf", 4);
    return (size_t)(o + 3 - out);
  }
  *o++ = '0';
  *o++ = 'x';
  *o++ = e ? '1' : '0';
  if (m) {
    *o++ = '.';
    for (int i = 12; i >= 0 && m; --i) {
      *o++ = hex[(m >> (4 * i)) & 0xf];
      m &= (1ULL << (4 * i)) - 1;
    }
  }
  int x = e == 0 ? (bits << 1 ? -1022 : 0) : e - 1023;
  *o++ = 'p';
  *o++ = x < 0 ? '-' : '+';
  if (x < 0) x = -x;
  char d[8];
  int nd = 0;
  do d[nd++] = (char)('0' + x % 10); while ((x /= 10) > 0);
  while (nd > 0) *o++ = d[--nd];
  *o = '\0';
  return (size_t)(o - out);
}

/* The inverse of hex_double for what it writes; -1 for anything else. */
static int hex_parse(const char *t, size_t len, double *v) {
  const char *p = t, *end = t + len;
  uint64_t sign = 0;
  if (p < end && *p == '-') {
    sign = 1ULL << 63;
    ++p;
  }
  if (end - p < 3 || p[0] != '0' || p[1] != 'x' || (p[2] != '0' && p[2] != '1')) return -1;
  int lead = p[2] - '0';
  p += 3;
  uint64_t m = 0;
  if (p < end && *p == '.') {
    int i = 12;
    for (++p; p < end && *p != 'p'; ++p, --i) {
      int h = *p >= '0' && *p <= '9' ? *p - '0' : *p >= 'a' && *p <= 'f' ? *p - 'a' + 10 : -1;
      if (h < 0 || i < 0) return -1;
      m |= (uint64_t)h << (4 * i);
    }
  }
  if (end - p < 3 || p[0] != 'p' || (p[1] != '+' && p[1] != '-')) return -1;
  int neg = p[1] == '-', x = 0;
  for (p += 2; p < end; ++p) {
    if (*p < '0' || *p > '9' || x > 100000) return -1;
    x = 10 * x + (*p - '0');
  }
  if (neg) x = -x;
  uint64_t bits;
  if (lead) {
    if (x < -1022 || x > 1023) return -1;
    bits = sign | (uint64_t)(x + 1023) << 52 | m;
  } else {
    if (m && x != -1022) return -1;
    bits = sign | m;
  }
  memcpy(v, &bits, sizeof bits);
  return 0;
}

void mo_rec_dbl(mo_strbuf *b, double v) {
  sep(b);
  if (isnan(v)) {
    unsigned long long bits;
    memcpy(&bits, &v, sizeof bits);
    mo_sb_printf(b, "nan:%016llx", bits);
  } else {
    char t[40];
    mo_sb_append(b, t, hex_double(v, t));
  }
}

void mo_rec_dbls(mo_strbuf *b, const double *v, int n) {
  for (int i = 0; i < n; ++i) mo_rec_dbl(b, v[i]);
}

void mo_rec_str(mo_strbuf *b, const char *s) {
  sep(b);
  mo_sb_printf(b, "=");
  for (const unsigned char *p = (const unsigned char *)s; *p; ++p) {
    if (*p <= ' ' || *p == '%' || *p == '#' || *p >= 0x7f) mo_sb_printf(b, "%%%02x", *p);
    else mo_sb_printf(b, "%c", *p);
  }
}

/* The next token: its start, *len its length. */
static const char *token(mo_rec_in *in, size_t *len) {
  if (in->bad) return NULL;
  while (*in->p == ' ') in->p++;
  const char *t = in->p;
  while (*in->p && *in->p != ' ') in->p++;
  *len = (size_t)(in->p - t);
  if (*len == 0) in->bad = 1;
  return *len ? t : NULL;
}

long mo_rec_get_int(mo_rec_in *in) {
  size_t len;
  const char *t = token(in, &len);
  if (!t) return 0;
  char *end;
  errno = 0;
  long v = strtol(t, &end, 10);
  if (end != t + len || errno) in->bad = 1;
  return v;
}

double mo_rec_get_dbl(mo_rec_in *in) {
  size_t len;
  const char *t = token(in, &len);
  if (!t) return NAN;
  char *end;
  double v;
  if (len > 4 && !strncmp(t, "nan:", 4)) {
    unsigned long long bits = strtoull(t + 4, &end, 16);
    memcpy(&v, &bits, sizeof v);
  } else if (hex_parse(t, len, &v) == 0) {
    return v;
  } else {
    v = strtod(t, &end);
  }
  if (end != t + len) in->bad = 1;
  return v;
}

void mo_rec_get_dbls(mo_rec_in *in, double *v, int n) {
  for (int i = 0; i < n; ++i) v[i] = mo_rec_get_dbl(in);
}

static int hexval(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  return -1;
}

void mo_rec_get_str(mo_rec_in *in, char *buf, size_t cap) {
  size_t len;
  const char *t = token(in, &len);
  buf[0] = '\0';
  if (!t || t[0] != '=') {
    in->bad = 1;
    return;
  }
  size_t o = 0;
  for (size_t i = 1; i < len && o + 1 < cap; ++i) {
    int c = (unsigned char)t[i];
    if (c == '%') {
      int hi = i + 2 < len ? hexval(t[i + 1]) : -1, lo = i + 2 < len ? hexval(t[i + 2]) : -1;
      if (hi < 0 || lo < 0) {
        in->bad = 1;
        return;
      }
      c = hi * 16 + lo;
      i += 2;
    }
    buf[o++] = (char)c;
  }
  buf[o] = '\0';
}

void mo_rec_eval(mo_strbuf *b, const mo_eval *e) {
  mo_rec_int(b, e->ok);
  mo_rec_dbl(b, e->f);
  mo_rec_dbls(b, e->c, MO_MAX_CONS);
  mo_rec_dbls(b, e->metric, MO_METRIC_COUNT);
  mo_rec_int(b, e->cycles);
  mo_rec_int(b, e->converged);
  mo_rec_dbl(b, e->residual);
  mo_rec_int(b, e->invalid);
  mo_rec_dbl(b, e->excess);
  mo_rec_int(b, e->nwarn);
  mo_rec_str(b, e->warn_codes);
  mo_rec_str(b, e->msg);
}

void mo_rec_get_eval(mo_rec_in *in, mo_eval *e) {
  e->ok = (int)mo_rec_get_int(in);
  e->f = mo_rec_get_dbl(in);
  mo_rec_get_dbls(in, e->c, MO_MAX_CONS);
  mo_rec_get_dbls(in, e->metric, MO_METRIC_COUNT);
  e->cycles = (int)mo_rec_get_int(in);
  e->converged = (int)mo_rec_get_int(in);
  e->residual = mo_rec_get_dbl(in);
  e->invalid = (int)mo_rec_get_int(in);
  e->excess = mo_rec_get_dbl(in);
  e->nwarn = (int)mo_rec_get_int(in);
  mo_rec_get_str(in, e->warn_codes, sizeof e->warn_codes);
  mo_rec_get_str(in, e->msg, sizeof e->msg);
}

/* ---- one rank without MPI ------------------------------------------------------------ */

#ifndef MORPHO_MPI
int mo_dist_init(int *argc, char ***argv, mo_error *err) {
  (void)argc;
  (void)argv;
  (void)err;
  return MO_OK;
}
int mo_dist_rank(void) { return 0; }
int mo_dist_size(void) { return 1; }
int mo_dist_agree(int status, mo_error *err) {
  (void)err;
  return status;
}
int mo_dist_agree_any(int status, mo_error *err) {
  (void)err;
  return status;
}
void mo_dist_finalize(void) {}
void mo_dist_abort(int code) { (void)code; }
int mo_dist_run(const mo_tasks *b, const int *pending, int npending, mo_error *err) {
  return run_local(b, pending, npending, err);
}
#endif
