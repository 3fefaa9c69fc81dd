// Placeholder translation unit until the library's first source lands; remove it then.
