//! The explorer's single page: HTML, CSS and JavaScript written for it (no library, no CDN),
//! compiled into the binary. The token is put into the page so that its requests carry it.

const HTML: &str = include_str!("page/index.html");
const CSS: &str = include_str!("page/style.css");
const JS: &str = include_str!("page/app.js");

/// The page with its style, script and the session's token in it (the token is hex, so it
/// needs no escaping in a JavaScript string).
pub fn html(token: &str) -> String {
    debug_assert!(token.bytes().all(|b| b.is_ascii_hexdigit()));
    HTML.replace("/*STYLE*/", CSS)
        .replace("/*SCRIPT*/", &JS.replace("__TOKEN__", token))
}

#[cfg(test)]
mod tests {
    #[test]
    fn the_page_carries_its_token_script_and_style() {
        let p = super::html("00ff");
        assert!(p.contains("const TOKEN = \"00ff\""));
        assert!(p.contains("<style>") && p.contains("function refreshAll"));
        assert!(!p.contains("__TOKEN__") && !p.contains("/*SCRIPT*/"));
        // nothing loaded from elsewhere
        assert!(
            !p.contains("http://") && !p.contains("https://"),
            "external resource"
        );
    }
}
