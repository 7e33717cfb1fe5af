/*
 * morpho/export.h: symbol export and C++ linkage of the public API.
 *
 * Every public function is declared MO_API.  The shared library is built
 * with -fvisibility=hidden, so MO_API functions are the only symbols it
 * exports; the static library holds the internal ones too, for the morpho
 * tool and the tests.
 */
#ifndef MORPHO_EXPORT_H
#define MORPHO_EXPORT_H

#if defined(__GNUC__) || defined(__clang__)
#define MO_API __attribute__((visibility("default")))
#else
#define MO_API
#endif

#ifdef __cplusplus
#define MO_BEGIN_DECLS extern "C" {
#define MO_END_DECLS }
#else
#define MO_BEGIN_DECLS
#define MO_END_DECLS
#endif

#endif
