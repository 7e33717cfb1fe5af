/* base/outset.c: output files committed as one set, with a manifest (see base/outset.h). */
#include "base/outset.h"

#include <dirent.h>
#include <errno.h>
#include <inttypes.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include <jansson.h>

#include "base/jsonpath.h"
#include "base/xxh64.h"

#define MANIFEST_FORMAT "morpho-outputs-2" /* 1 had FNV-1a checksums */

/* Size and XXH64 checksum of a file; -1 if it cannot be read. */
static int digest_file(const char *path, long long *bytes, uint64_t *sum) {
  FILE *fp = fopen(path, "rb");
  if (!fp) return -1;
  unsigned char buf[65536];
  mo_xxh64_state h;
  mo_xxh64_begin(&h);
  long long n = 0;
  size_t got;
  while ((got = fread(buf, 1, sizeof buf, fp)) > 0) {
    mo_xxh64_add(&h, buf, got);
    n += (long long)got;
  }
  int bad = ferror(fp);
  fclose(fp);
  if (bad) return -1;
  *bytes = n;
  *sum = mo_xxh64_end(&h);
  return 0;
}

/* A temporary that mo_afile_open made for name: ".NAME.XXXXXX". */
static int is_temp_of(const char *entry, const char *name) {
  size_t n = strlen(name);
  return entry[0] == '.' && strncmp(entry + 1, name, n) == 0 && entry[n + 1] == '.' && strlen(entry + n + 2) == 6;
}

static void remove_stale(const char *dir, const char *const *names, int n) {
  DIR *d = opendir(dir);
  if (!d) return;
  struct dirent *e;
  char path[4200];
  while ((e = readdir(d))) {
    int ours = is_temp_of(e->d_name, MO_OUTSET_MANIFEST);
    for (int i = 0; !ours && i < n; ++i) ours = is_temp_of(e->d_name, names[i]);
    if (ours && mo_path_join(path, sizeof path, dir, e->d_name) == 0) unlink(path);
  }
  closedir(d);
}

int mo_outset_begin(mo_outset *o, const char *dir, const char *const *names, int n, const mo_interrupt *stop,
                    mo_error *err) {
  /* field by field: the 16 file slots' paths make the struct 130 KB, and
   * zeroing it all touched 32 fresh pages (7.5 us each on this VM) */
  o->n = 0;
  o->stop = NULL;
  o->made_dir = 0;
  o->at_step = NULL;
  o->user = NULL;
  if (n > MO_OUTSET_MAX) return mo_fail(err, MO_EINTERNAL, "an output set of %d files, at most %d", n, MO_OUTSET_MAX);
  if (strlen(dir) >= sizeof o->dir) return mo_fail(err, MO_EIO, "%s: path too long", dir);
  snprintf(o->dir, sizeof o->dir, "%s", dir);
  o->n = n;
  for (int i = 0; i < n; ++i) {
    o->name[i] = names[i];
    mo_afile_clear(&o->file[i]);
    o->written[i] = 0;
    mo_xxh64_begin(&o->sum[i]);
  }
  o->stop = stop;
  o->made_dir = !mo_is_dir(dir);
  int st = mo_mkdirs(dir, err);
  if (st != MO_OK) return st;
  remove_stale(dir, names, n);
  return MO_OK;
}

FILE *mo_outset_open(mo_outset *o, int i, int unsynced, mo_error *err) {
  char path[4200];
  if (mo_path_join(path, sizeof path, o->dir, o->name[i]) != 0) {
    mo_fail(err, MO_EIO, "%s: path too long", o->dir);
    return NULL;
  }
  if (mo_afile_open(&o->file[i], path, err) != MO_OK) return NULL;
  o->file[i].unsynced = unsynced;
  return o->file[i].fp;
}

int mo_outset_write(mo_outset *o, int i, const void *data, size_t len) {
  if (len && fwrite(data, 1, len, o->file[i].fp) != len) return -1;
  mo_xxh64_add(&o->sum[i], data, len);
  o->written[i] += (long long)len;
  return 0;
}

int mo_outset_put(mo_outset *o, int i, const char *data, size_t len, int unsynced, mo_error *err) {
  FILE *fp = mo_outset_open(o, i, unsynced, err);
  if (!fp) return MO_EIO;
  if (mo_outset_write(o, i, data, len) != 0) return mo_fail(err, MO_EIO, "%s/%s: write failed", o->dir, o->name[i]);
  return MO_OK;
}

int mo_outset_stopped(const mo_outset *o) { return mo_interrupt_raised(o->stop); }

void mo_outset_abort(mo_outset *o) {
  for (int i = 0; i < o->n; ++i) mo_afile_abort(&o->file[i]);
  if (o->made_dir) rmdir(o->dir); /* fails, as it should, once the set's files are in it */
}

static void step(mo_outset *o, int *k, const char *what) {
  if (o->at_step) o->at_step(o->user, *k, what);
  ++*k;
}

/* Whether every byte of closed file i went through mo_outset_write. */
static int summed_as_written(const mo_outset *o, int i) {
  struct stat sb;
  return stat(o->file[i].tmp, &sb) == 0 && (long long)sb.st_size == o->written[i];
}

/* Close every temporary (without renaming) and take its size and checksum. */
static int seal(mo_outset *o, long long *bytes, uint64_t *sum, mo_error *err) {
  for (int i = 0; i < o->n; ++i) {
    mo_afile *f = &o->file[i];
    if (!f->fp) continue;
    int st = mo_afile_close(f, err);
    if (st != MO_OK) return st;
    if (summed_as_written(o, i)) {
      bytes[i] = o->written[i];
      sum[i] = mo_xxh64_end(&o->sum[i]);
    } else if (digest_file(f->tmp, &bytes[i], &sum[i]) != 0) {
      return mo_fail(err, MO_EIO, "%s: cannot read back", f->path);
    }
  }
  return MO_OK;
}

static char *manifest_text(const mo_outset *o, const long long *bytes, const uint64_t *sum) {
  json_t *files = json_array();
  int bad = !files;
  for (int i = 0; !bad && i < o->n; ++i) {
    if (!o->file[i].tmp[0]) continue;
    char hex[17];
    snprintf(hex, sizeof hex, "%016" PRIx64, sum[i]);
    bad = mo_json_push(files, json_pack("{s:s, s:I, s:s}", "name", o->name[i], "bytes", (json_int_t)bytes[i],
                                                 "xxh64", hex)) != 0; /* a file missing from it would be vouched for */
  }
  if (bad) {
    json_decref(files);
    return NULL;
  }
  json_t *m = json_pack("{s:s, s:o}", "format", MANIFEST_FORMAT, "files", files);
  char *text = m ? mo_json_dump(m, JSON_INDENT(2), 0) : NULL;
  json_decref(m);
  return text;
}

/* The manifest's text and its temporary, written before anything is renamed
 * (what may fail for want of memory or space fails while the old set still stands). */
static int stage_manifest(mo_outset *o, const long long *bytes, const uint64_t *sum, mo_afile *man, char *path,
                          size_t cap, mo_error *err) {
  if (mo_path_join(path, cap, o->dir, MO_OUTSET_MANIFEST) != 0) return mo_fail(err, MO_EIO, "%s: path too long", o->dir);
  char *text = manifest_text(o, bytes, sum);
  if (!text) return mo_fail(err, MO_ENOMEM, "%s: out of memory for the manifest", o->dir);
  int st = mo_afile_open(man, path, err);
  size_t len = strlen(text);
  if (st == MO_OK) {
    man->unsynced = 1;
    if (fwrite(text, 1, len, man->fp) != len) st = mo_fail(err, MO_EIO, "%s: write failed", path);
  }
  if (st == MO_OK) st = mo_afile_close(man, err);
  free(text);
  return st;
}

static int rename_step(mo_afile *f, const char *path, mo_error *err) {
  if (mo_move_into_place(f->tmp, path) != 0) return mo_fail(err, MO_EIO, "%s: cannot rename into place (%s)", path, strerror(errno));
  f->tmp[0] = '\0';
  return MO_OK;
}

int mo_outset_commit(mo_outset *o, mo_error *err) {
  long long bytes[MO_OUTSET_MAX] = {0};
  uint64_t sum[MO_OUTSET_MAX] = {0};
  if (mo_outset_stopped(o)) {
    mo_outset_abort(o);
    return mo_fail(err, MO_EINTERRUPTED, "%s: interrupted before the outputs were committed, nothing written", o->dir);
  }
  mo_afile man;
  mo_afile_clear(&man);
  char path[4200];
  int st = seal(o, bytes, sum, err);
  if (st == MO_OK) st = stage_manifest(o, bytes, sum, &man, path, sizeof path, err);
  if (st != MO_OK) {
    mo_afile_abort(&man);
    mo_outset_abort(o);
    return st;
  }
  int k = 0;
  step(o, &k, "remove manifest");
  if (unlink(path) != 0 && errno != ENOENT) st = mo_fail(err, MO_EIO, "%s: cannot remove the old manifest (%s)", path, strerror(errno));
  for (int i = 0; st == MO_OK && i < o->n; ++i) {
    mo_afile *f = &o->file[i];
    if (!f->tmp[0]) continue;
    step(o, &k, o->name[i]);
    st = rename_step(f, f->path, err);
  }
  if (st == MO_OK) {
    step(o, &k, "write manifest");
    st = rename_step(&man, path, err);
  }
  mo_afile_abort(&man);
  mo_outset_abort(o);
  return st;
}

/* One entry of a manifest against the file it names: 1 agrees, -1 not (err says why). */
static int check_entry(const char *dir, const json_t *e, mo_error *err) {
  const char *name = json_string_value(json_object_get(e, "name"));
  const char *hex = json_string_value(json_object_get(e, "xxh64"));
  json_t *b = json_object_get(e, "bytes");
  char path[4200], want[17];
  if (!name || !hex || !json_is_integer(b) || strchr(name, '/') || mo_path_join(path, sizeof path, dir, name) != 0) {
    mo_fail(err, MO_EIO, "%s/%s: a malformed entry", dir, MO_OUTSET_MANIFEST);
    return -1;
  }
  long long bytes;
  uint64_t sum;
  if (digest_file(path, &bytes, &sum) != 0) {
    mo_fail(err, MO_EIO, "%s: listed in the manifest but missing or unreadable", path);
    return -1;
  }
  snprintf(want, sizeof want, "%016" PRIx64, sum);
  if (bytes != (long long)json_integer_value(b) || strcmp(want, hex) != 0) {
    mo_fail(err, MO_EIO, "%s: %lld bytes, checksum %s; the manifest lists %lld bytes, %s", path, bytes, want,
            (long long)json_integer_value(b), hex);
    return -1;
  }
  return 1;
}

int mo_outset_check(const char *dir, mo_error *err) {
  char path[4200];
  if (mo_path_join(path, sizeof path, dir, MO_OUTSET_MANIFEST) != 0) {
    mo_fail(err, MO_EIO, "%s: path too long", dir);
    return -1;
  }
  if (!mo_is_file(path)) return 0;
  json_error_t je;
  json_t *m = json_load_file(path, 0, &je);
  json_t *files = m ? json_object_get(m, "files") : NULL;
  const char *format = m ? json_string_value(json_object_get(m, "format")) : NULL;
  int r = 1;
  if (!json_is_array(files) || !format || strcmp(format, MANIFEST_FORMAT) != 0) {
    mo_fail(err, MO_EIO, "%s: not a %s manifest", path, MANIFEST_FORMAT);
    r = -1;
  }
  for (size_t i = 0; r == 1 && i < json_array_size(files); ++i) r = check_entry(dir, json_array_get(files, i), err);
  json_decref(m);
  return r;
}
