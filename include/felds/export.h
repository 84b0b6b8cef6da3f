/* felds — what libfelds exports. The library is built with hidden visibility: only the
 * declarations between FELDS_BEGIN_DECLS and FELDS_END_DECLS in the public headers are
 * exported (tests/symbols.sh checks that each carries the felds_ prefix), and they are
 * declared with C linkage for C++ callers. */
#ifndef FELDS_EXPORT_H
#define FELDS_EXPORT_H

#if defined(__cplusplus)
#define FELDS_EXTERN_C_BEGIN extern "C" {
#define FELDS_EXTERN_C_END }
#else
#define FELDS_EXTERN_C_BEGIN
#define FELDS_EXTERN_C_END
#endif

#if defined(__GNUC__)
#define FELDS_BEGIN_DECLS _Pragma("GCC visibility push(default)") FELDS_EXTERN_C_BEGIN
#define FELDS_END_DECLS FELDS_EXTERN_C_END _Pragma("GCC visibility pop")
#else
#define FELDS_BEGIN_DECLS FELDS_EXTERN_C_BEGIN
#define FELDS_END_DECLS FELDS_EXTERN_C_END
#endif

#endif
