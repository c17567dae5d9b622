"""
What a person reads: figures (matplotlib, headless), tables and progress lines (tqdm).

May import ``core``; never ``io``, ``nodes``, ``commands`` or ``runner``.
"""
