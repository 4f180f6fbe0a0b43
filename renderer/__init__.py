"""moderngl (headless EGL) renderer: G-buffer, shadowed direct light, SSAO, SSDO, SSR."""
