//! The names a model's C header and Python package define beside the Rust ones, checked when
//! the model is read and against the other models of the workspace: a model name the Rust side
//! accepts can still be a Python keyword (`lambda`), hide a module Python imports (`numpy`,
//! `platform`), spell a file name too long for the file system, or define a C identifier another
//! model's header defines too (`arm` and `arm_base` both define `ARM_BASE_PARAMETERS`).

/// The longest model name: its files (`cmake/<name>_dynamicsConfigVersion.cmake`, ...) and the
/// C identifiers made from it must stay well within the file systems' 255 bytes a name.
pub const MAX_MODEL_NAME: usize = 100;

/// Python's keywords that are snake_case (the soft keywords `match`, `case` and `type` are
/// names a module may have).
const PYTHON_KEYWORDS: &[&str] = &[
    "and", "as", "assert", "async", "await", "break", "class", "continue", "def", "del", "elif",
    "else", "except", "finally", "for", "from", "global", "if", "import", "in", "is", "lambda",
    "nonlocal", "not", "or", "pass", "raise", "return", "try", "while", "with", "yield",
];

/// The packages the Python bindings are built and run with, and those a robotics user imports
/// beside them: a package of the model's name would hide one or be hidden by it.
const PYTHON_PACKAGES: &[&str] = &[
    "numpy",
    "pyo3",
    "maturin",
    "pip",
    "setuptools",
    "wheel",
    "scipy",
    "pandas",
    "matplotlib",
    "pinocchio",
    "example_robot_data",
    "dask",
    "distributed",
    "torch",
    "jax",
    "casadi",
    "pytest",
];

/// The modules of Python's standard library (3.9 to 3.13, those with snake_case names): a
/// package of such a name cannot be imported, for the standard library comes first on
/// `sys.path`.
const PYTHON_STANDARD_MODULES: &[&str] = &[
    "abc",
    "aifc",
    "antigravity",
    "argparse",
    "array",
    "ast",
    "asynchat",
    "asyncio",
    "asyncore",
    "atexit",
    "audioop",
    "base64",
    "bdb",
    "binascii",
    "bisect",
    "builtins",
    "bz2",
    "calendar",
    "cgi",
    "cgitb",
    "chunk",
    "cmath",
    "cmd",
    "code",
    "codecs",
    "codeop",
    "collections",
    "colorsys",
    "compileall",
    "concurrent",
    "configparser",
    "contextlib",
    "contextvars",
    "copy",
    "copyreg",
    "crypt",
    "csv",
    "ctypes",
    "curses",
    "dataclasses",
    "datetime",
    "dbm",
    "decimal",
    "difflib",
    "dis",
    "distutils",
    "doctest",
    "email",
    "encodings",
    "ensurepip",
    "enum",
    "errno",
    "faulthandler",
    "fcntl",
    "filecmp",
    "fileinput",
    "fnmatch",
    "fractions",
    "ftplib",
    "functools",
    "gc",
    "genericpath",
    "getopt",
    "getpass",
    "gettext",
    "glob",
    "graphlib",
    "grp",
    "gzip",
    "hashlib",
    "heapq",
    "hmac",
    "html",
    "http",
    "idlelib",
    "imaplib",
    "imghdr",
    "imp",
    "importlib",
    "inspect",
    "io",
    "ipaddress",
    "itertools",
    "json",
    "keyword",
    "lib2to3",
    "linecache",
    "locale",
    "logging",
    "lzma",
    "mailbox",
    "mailcap",
    "marshal",
    "math",
    "mimetypes",
    "mmap",
    "modulefinder",
    "msilib",
    "msvcrt",
    "multiprocessing",
    "netrc",
    "nis",
    "nntplib",
    "nt",
    "ntpath",
    "nturl2path",
    "numbers",
    "opcode",
    "operator",
    "optparse",
    "os",
    "ossaudiodev",
    "pathlib",
    "pdb",
    "pickle",
    "pickletools",
    "pipes",
    "pkgutil",
    "platform",
    "plistlib",
    "poplib",
    "posix",
    "posixpath",
    "pprint",
    "profile",
    "pstats",
    "pty",
    "pwd",
    "py_compile",
    "pyclbr",
    "pydoc",
    "pydoc_data",
    "pyexpat",
    "queue",
    "quopri",
    "random",
    "re",
    "readline",
    "reprlib",
    "resource",
    "rlcompleter",
    "runpy",
    "sched",
    "secrets",
    "select",
    "selectors",
    "shelve",
    "shlex",
    "shutil",
    "signal",
    "site",
    "smtpd",
    "smtplib",
    "sndhdr",
    "socket",
    "socketserver",
    "spwd",
    "sqlite3",
    "sre_compile",
    "sre_constants",
    "sre_parse",
    "ssl",
    "stat",
    "statistics",
    "string",
    "stringprep",
    "struct",
    "subprocess",
    "sunau",
    "symtable",
    "sys",
    "sysconfig",
    "syslog",
    "tabnanny",
    "tarfile",
    "telnetlib",
    "tempfile",
    "termios",
    "textwrap",
    "this",
    "threading",
    "time",
    "timeit",
    "tkinter",
    "token",
    "tokenize",
    "tomllib",
    "trace",
    "traceback",
    "tracemalloc",
    "tty",
    "turtle",
    "turtledemo",
    "types",
    "typing",
    "unicodedata",
    "unittest",
    "urllib",
    "uu",
    "uuid",
    "venv",
    "warnings",
    "wave",
    "weakref",
    "webbrowser",
    "winreg",
    "winsound",
    "wsgiref",
    "xdrlib",
    "xml",
    "xmlrpc",
    "zipapp",
    "zipfile",
    "zipimport",
    "zlib",
    "zoneinfo",
];

/// What is wrong with `name` as the name of the model's files and, with `python`, of its
/// Python package; `None` when nothing is.
pub fn model_name_problem(name: &str, python: bool) -> Option<String> {
    let length = name.len();
    if length > MAX_MODEL_NAME {
        return Some(format!(
            "model name `{}...` is {length} characters long, more than {MAX_MODEL_NAME}: the model's files and C identifiers are named after it",
            &name[..20]
        ));
    }
    if !python {
        return None;
    }
    let why = if PYTHON_KEYWORDS.contains(&name) {
        format!("is a Python keyword (`import {name}` is a syntax error)")
    } else if PYTHON_STANDARD_MODULES.contains(&name) {
        format!(
            "is a module of Python's standard library, which `import {name}` finds first: the package could not be imported"
        )
    } else if PYTHON_PACKAGES.contains(&name) {
        format!(
            "is the Python package `{name}`, which the bindings or their users import beside them: one would hide the other"
        )
    } else {
        return None;
    };
    Some(format!(
        "model name `{name}` {why}; with `python = true` it names the Python package: choose another name"
    ))
}

/// The identifiers a generated C header declares at file scope: its macros, types and
/// functions.
pub fn c_identifiers(header: &str) -> Vec<String> {
    let word = |text: &str| -> String {
        text.chars()
            .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
            .collect()
    };
    let mut out = Vec::new();
    for line in header.lines() {
        let declared = if let Some(rest) = line.strip_prefix("#define ") {
            word(rest)
        } else if let Some(rest) = line.strip_prefix("typedef struct ") {
            word(rest)
        } else if let Some(rest) = line.strip_prefix("} ") {
            word(rest)
        } else if let Some(rest) = ["int32_t ", "const char *"]
            .iter()
            .find_map(|p| line.strip_prefix(p))
        {
            word(rest)
        } else {
            continue;
        };
        if !declared.is_empty() && !out.contains(&declared) {
            out.push(declared);
        }
    }
    out
}

/// The first C identifier the header `header` declares that one of `known` (model name, header
/// text) declares too: the identifier and that model.
pub fn c_clash<'a>(known: &[(&'a str, &str)], header: &str) -> Option<(String, &'a str)> {
    let identifiers = c_identifiers(header);
    known.iter().find_map(|(model, other)| {
        let theirs = c_identifiers(other);
        identifiers
            .iter()
            .find(|i| theirs.contains(i))
            .map(|i| (i.clone(), *model))
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn python_names_that_cannot_be_imported_are_refused() {
        for name in ["lambda", "numpy", "platform", "pinocchio"] {
            let problem = model_name_problem(name, true).unwrap();
            assert!(
                problem.starts_with(&format!("model name `{name}` is")),
                "{problem}"
            );
            assert_eq!(model_name_problem(name, false), None);
        }
        assert_eq!(model_name_problem("two_puma", true), None);
        // Soft keywords are names a module may have.
        assert_eq!(model_name_problem("match", true), None);
        let long = "a".repeat(MAX_MODEL_NAME + 1);
        assert!(
            model_name_problem(&long, false)
                .unwrap()
                .contains("101 characters long")
        );
        assert_eq!(model_name_problem(&"a".repeat(MAX_MODEL_NAME), false), None);
    }

    #[test]
    fn every_file_scope_identifier_of_a_header_is_found() {
        let header = "#ifndef ARM_DYNAMICS_H\n#define ARM_DYNAMICS_H\n#define ARM_DOF 2\n/** doc */\n#define ARM_BASE_PARAMETERS 5\ntypedef struct arm_params {\n    double arm_mass; /**< m */\n} arm_params;\nconst char *arm_coordinate_name(uint32_t index);\nint32_t arm_mass_matrix(const arm_params *p);\n";
        assert_eq!(
            c_identifiers(header),
            [
                "ARM_DYNAMICS_H",
                "ARM_DOF",
                "ARM_BASE_PARAMETERS",
                "arm_params",
                "arm_coordinate_name",
                "arm_mass_matrix"
            ]
        );
        let other = "#ifndef ARM_BASE_DYNAMICS_H\n#define ARM_BASE_PARAMETERS 13\n";
        assert_eq!(
            c_clash(&[("arm", header)], other),
            Some(("ARM_BASE_PARAMETERS".to_string(), "arm"))
        );
        assert_eq!(
            c_clash(&[("arm", header)], "#define ARM_BASE_DOF 3\n"),
            None
        );
    }
}
