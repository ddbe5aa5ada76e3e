/*
 * init_fini.c - _init/_fini stubs.
 *
 * newlib's __libc_init_array()/__libc_fini_array() call _init()/_fini(), which
 * normally come from crti.o/crtn.o of the startup files. This port links with
 * -nostartfiles (own vector table and reset handler), so provide empty ones.
 * Constructors still run through .init_array.
 */
void _init(void);
void _fini(void);

void _init(void)
{
}

void _fini(void)
{
}
