#!/usr/bin/env python3
"""The docs checker fails on each kind of drift it guards against: a changed printed
number, a quoted results row changed or reordered, a C++ snippet that does not compile,
a marker with a typo, a marker away from its block; and passes on a document that says
what its examples print."""
import os
import subprocess
import sys
import tempfile
import unittest

CHECKER = os.path.join(os.path.dirname(os.path.abspath(__file__)), "check_docs.py")
RESULTS = "| a | b |\n| --- | --- |\n| 1 | 2 |\n| 3 | 4 |\n| 5 | 6 |\n"

GOOD = """# A page

<!-- checked: python -->
```python
print(f"{2 / 3:.3f}")
```

prints

```
0.667
```

<!-- checked: shell -->
```
echo "l RMSE 1.74 mm"
```

```
l RMSE 1.74 mm
```

<!-- checked: output of `printf '| x |\\n| %s |\\n' 7` -->
| x |
| 7 |

<!-- checked: rows of results.md -->
| a | b |
| --- | --- |
| 1 | 2 |
| 5 | 6 |

```cpp
int Twice(int x) { return 2 * x; }
```
"""


class CheckDocsTest(unittest.TestCase):
    def run_checker(self, text):
        with tempfile.TemporaryDirectory() as source, tempfile.TemporaryDirectory() as build:
            os.makedirs(os.path.join(source, "data"))
            with open(os.path.join(source, "results.md"), "w") as f:
                f.write(RESULTS)
            page = os.path.join(source, "page.md")
            with open(page, "w") as f:
                f.write(text)
            command = [sys.executable, CHECKER, "--source", source, "--build", build, page]
            cxx = os.environ.get("CXX_FOR_SNIPPETS")
            if cxx:
                command += ["--cxx", cxx]
            return subprocess.run(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                  text=True)

    def assert_fails(self, text, message):
        result = self.run_checker(text)
        self.assertNotEqual(result.returncode, 0, result.stdout)
        self.assertIn(message, result.stderr)

    def test_a_true_page_passes(self):
        result = self.run_checker(GOOD)
        self.assertEqual(result.returncode, 0, result.stderr)
        self.assertIn("checked 1 Python examples, 1 shell examples, 1 printed outputs, "
                      "1 tables of results", result.stdout)

    def test_a_changed_number_fails(self):
        self.assert_fails(GOOD.replace("0.667", "0.666"), "does not show what the example")
        self.assert_fails(GOOD.replace("| 7 |\n\n", "| 8 |\n\n"),
                          "does not show what the example")
        self.assert_fails(GOOD.replace("l RMSE 1.74 mm\n```\n", "l RMSE 1.73 mm\n```\n"),
                          "does not show what the example")

    def test_a_changed_or_reordered_results_row_fails(self):
        self.assert_fails(GOOD.replace("| 5 | 6 |\n\n", "| 5 | 7 |\n\n"), "is not in")
        self.assert_fails(GOOD.replace("| 1 | 2 |\n| 5 | 6 |", "| 5 | 6 |\n| 1 | 2 |"),
                          "out of the order")

    def test_a_marker_with_a_typo_or_without_its_block_fails(self):
        self.assert_fails(GOOD.replace("<!-- checked: python -->", "<!-- checkd: python -->"),
                          "not a marker this checker knows")
        self.assert_fails(GOOD.replace("<!-- checked: python -->",
                                       "<!-- checked: python -->\n\nSome prose."),
                          "a marker without its block")

    @unittest.skipUnless(os.environ.get("CXX_FOR_SNIPPETS"), "no compiler given")
    def test_a_snippet_that_does_not_compile_fails(self):
        self.assert_fails(GOOD.replace("return 2 * x;", "return 2 * y;"),
                          "does not compile")


if __name__ == "__main__":
    unittest.main()
