/* The page serve answers GET / with: cli/serve_page.html, built into the binary by the
 * assembler's .incbin (GNU as, for gcc and aarch64-linux-gnu-gcc alike), so there is no
 * generator and no build step for the page; the Makefile makes this object depend on the
 * HTML file. */
#include "lp_serve.h"

__asm__(".section .rodata\n"
        ".balign 16\n"
        ".global lp_serve_page\n"
        "lp_serve_page:\n"
        ".incbin \"cli/serve_page.html\"\n"
        ".byte 0\n"
        ".global lp_serve_page_end\n"
        "lp_serve_page_end:\n"
        ".previous\n");

extern const char lp_serve_page_end[];

size_t lp_serve_page_len(void) { return (size_t)(lp_serve_page_end - lp_serve_page) - 1; }
